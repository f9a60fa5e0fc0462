"""argparse types shared by the scripts and the benchmarks: a bad count is
refused by argparse (a usage line, exit 2) before anything runs or is
deleted, instead of a traceback later."""
import argparse


def positive_int(text):
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a whole number")
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def positive_float(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a number")
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
    return value


def positive_int_list(text):
    """'2,4,8': whole numbers >= 1, comma-separated"""
    items = [t for t in text.split(",") if t.strip()]
    if not items:
        raise argparse.ArgumentTypeError(f"'{text}': give whole numbers >= 1, comma-separated")
    return [positive_int(t.strip()) for t in items]
