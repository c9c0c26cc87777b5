"""Exceptions raised by ecompass."""


class InputError(ValueError):
    """Bad input: the message names the argument, column or file at fault.

    The CLI prints it as one line and exits with status 2.
    """


class AlgorithmError(Exception):
    """An algorithm under test crashed, hung or printed malformed output."""


def install_hint(extra: str) -> str:
    """How to install an optional extra, in the words of README.md's Install
    section: the package index's name, and the same from a clone (the
    package is installed from its source tree until it is on the index)."""
    return f"pip install 'ecompass[{extra}]' (from a clone: pip install '.[{extra}]')"
