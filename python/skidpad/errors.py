"""The exceptions of skidpad. Every error raised by the Rust library arrives as one of these,
with the library's message (naming the field or option and what was expected)."""


class SkidpadError(Exception):
    """Base class of every skidpad error."""


class InvalidInputError(SkidpadError, ValueError):
    """Bad input: a value out of range, an unknown option, an option that would not act, an
    invalid car or tyre file. The command line exits with code 2 for these."""


class NumericalError(SkidpadError):
    """A numerical outcome that is not a result: no equilibrium where one was looked for, a
    failed integration, a design with no solution. The command line exits with code 1."""
