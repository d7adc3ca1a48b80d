"""The terminal: progress bars only on a terminal, library chatter in the log, the global
options of the command line."""

import io
import logging
import os
import sys

import pytest

from voxmocap.cli import build_parser, main
from voxmocap.terminal import Progress, library_output_to_log, setup_logging


class _Tty(io.StringIO):
    def isatty(self):
        return True


def test_progress_is_drawn_on_a_terminal_and_not_into_a_log():
    tty, log = _Tty(), io.StringIO()
    for stream in (tty, log):
        bar = Progress(3, "work", stream=stream)
        for _ in range(3):
            bar.update()
        bar.close()
    assert "\r" in tty.getvalue() and "3/3" in tty.getvalue()
    assert log.getvalue() == ""
    quiet = _Tty()
    Progress(3, "work", stream=quiet, enabled=False).close()
    assert quiet.getvalue() == ""


def test_library_output_goes_to_the_log_unless_verbose(capfd, caplog):
    setup_logging(verbose=False)
    with caplog.at_level(logging.INFO, logger="voxmocap.terminal"):
        with library_output_to_log("lib"):
            print("Warp 1.0 initialized", flush=True)
            os.write(2, b"CUDA driver not available\n")  # written below Python, as C code does
    out, err = capfd.readouterr()
    assert "Warp" not in out and "CUDA" not in err
    assert "lib: Warp 1.0 initialized" in caplog.text and "lib: CUDA driver not available" in caplog.text
    setup_logging(verbose=True)
    try:
        with library_output_to_log("lib"):
            print("shown", flush=True)
        assert "shown" in capfd.readouterr().out
    finally:
        setup_logging(verbose=False)


def test_version_and_global_options(capsys):
    from voxmocap import __version__

    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0
    assert capsys.readouterr().out.strip() == f"voxmocap {__version__}"
    assert __version__ != "0+unknown"  # the installed package's metadata
    parser = build_parser()
    for argv in (["--quiet", "demo"], ["demo", "--quiet"]):
        args = parser.parse_args(argv)
        assert args.quiet and not args.verbose
    assert parser.parse_args(["--verbose", "train", "d"]).verbose
    assert not parser.parse_args(["train", "d"]).quiet
