"""Imported by the fork server (``start_method="forkserver"``): loads the compiled
window-search kernel once, so every worker forked from the server starts with it loaded."""

from formulations import search_kernel

search_kernel.warmup()
