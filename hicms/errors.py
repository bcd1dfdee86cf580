"""The one base class of hicms's named errors: what bad input raises, and what every entry point prints as a
short message instead of a traceback (``hicms.cli``)."""

from __future__ import annotations


class HicmsError(ValueError):
    """Bad input named: the message says the key or file, the value and what is allowed."""
