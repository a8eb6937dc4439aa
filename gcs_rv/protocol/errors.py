"""Typed errors of the protocol layer, so callers can tell bad input from a broken setup."""


class ProtocolError(Exception):
    """Base class of every error raised by gcs_rv.protocol."""


class DialectGenerationError(ProtocolError):
    """The dialect module could not be generated or imported (a setup problem, not input)."""


class FieldValueError(ProtocolError, ValueError):
    """A field value cannot be represented on the wire, or a received one is absurd."""
