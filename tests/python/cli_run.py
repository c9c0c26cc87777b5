"""The CLI run in-process for the tests: main(argv) with every warning an
error, so no NumPy warning can reach a user unseen."""
import warnings

from ecompass.cli import main


def run(argv, capsys):
    """(exit code, stdout, stderr) of ``ecompass ARGV``."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err
