"""``argparse`` types shared by the command line and the experiment scripts."""

import argparse


def positive_int(text):
    """An integer >= 1, or an ``argparse`` error naming the value."""
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {value}")
    return value


def non_negative_int(text):
    """An integer >= 0, or an ``argparse`` error naming the value."""
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be a non-negative integer, got {value}")
    return value


def positive_minutes(text):
    """A number of minutes > 0, or an ``argparse`` error naming the value."""
    value = float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be a positive number of minutes, got {text}")
    return value
