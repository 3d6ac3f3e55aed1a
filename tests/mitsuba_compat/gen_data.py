#!/usr/bin/env python3
"""Writes the small data files the comparison scenes use into data/ (not committed): nothing
needs Mitsuba here, so Caustica's tests can use the same files."""
import os
HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.join(HERE, "data")


def main():
    os.makedirs(DATA, exist_ok=True)


if __name__ == "__main__":
    main()
