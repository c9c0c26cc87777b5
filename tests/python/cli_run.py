"""The CLI run in-process for the tests: main(argv) with every warning an
error, so no NumPy warning can reach a user unseen; and the contract every
run keeps (docs/cli.md): no traceback, exit 0, 1 or 2, and a refusal is one
``ecompass: error:`` line."""

import warnings

from ecompass.cli import main


def run(argv, capsys):
    """(exit code, stdout, stderr) of ``ecompass ARGV``."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def assert_contract(code, err):
    assert "Traceback" not in err and "Warning" not in err, err
    assert code in (0, 1, 2), err
    if code == 2:
        assert len(err.splitlines()) == 1 and err.startswith("ecompass: error: "), err


def assert_refused(result, *fragments):
    code, out, err = result
    assert_contract(code, err)
    assert code == 2, err
    for fragment in fragments:
        assert fragment in err, err
