"""Command-line pieces shared by `python -m constitutive` and `python -m dem_validation`: a
parser whose errors are one line (exit 2, no usage dump, no traceback) and option types whose
messages say what was expected."""
import argparse


class OneLineParser(argparse.ArgumentParser):
    """argparse with a one-line error ("PROG: error: argument --x: expected ..."), exit 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def shown(text, limit=60):
    """repr of a user's text, cut to `limit` characters (a huge argument is not echoed whole)."""
    r = repr(text)
    return r if len(r) <= limit else f"{r[:limit]}... ({len(text)} characters)"


def number_option(convert, expected, accept, extra=None):
    """argparse type: convert(text), refused with "<expected>, got <value>" unless accept(value);
    `extra(value)` may add an explanation to the refusal."""

    def parse(text):
        try:
            value = convert(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{expected}, got {shown(text)}") from None
        if not accept(value):
            more = extra(value) if extra is not None else ""
            raise argparse.ArgumentTypeError(f"{expected}, got {value}{more}")
        return value

    return parse


def bounded_int(lo, hi, why=None):
    """argparse type: an integer in [lo, hi]; `why(value)` explains a value above hi."""
    return number_option(int, f"expected an integer from {lo} to {hi}", lambda v: lo <= v <= hi,
                         lambda v: f" ({why(v)})" if why is not None and v > hi else "")
