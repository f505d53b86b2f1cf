from comparisons.progress import progress_line


def test_disabled_progress_is_none():
    assert progress_line("bench", enabled=False) is None


def test_progress_rewrites_one_line_and_throttles(capsys):
    say = progress_line("window bench")
    say("step 1")
    say("step 2")            # within 0.2 s of the first: not written
    err = capsys.readouterr().err
    assert err == "\r\x1b[Kwindow bench: step 1"
