"""
The one way every loader reads a file: bounded, regular files only, YAML of a bounded size.

Every file the package reads from the outside (a network, a robot map, a calibration table, a
walker's controller file) goes through :func:`read_bounded` and :func:`parse_yaml`, so that no
file can hang a start-up or take unbounded memory:

* a FIFO, a device or a directory is refused without reading (opened non-blocking, so a FIFO
  without a writer cannot block), and at most ``limit`` + 1 bytes are ever read;
* text that is not UTF-8 is refused, naming the byte;
* YAML aliases can make a 500-byte file describe a list of a billion values (an "alias bomb"):
  the parsed document is walked, sharing nothing, and refused once it holds more than
  ``max_values`` values, before any loader looks at (or prints) one of them;
* a value the YAML constructor cannot build (an integer of more than 4300 digits, a date of
  month 13) is refused as invalid YAML, not raised as a bare ValueError.

:func:`shown` is the bounded ``repr`` for error messages: a value from a file is never printed
whole. Plain standard library and yaml, no numpy.
"""

import os
import reprlib
import stat

import yaml

#: Most values (scalars, lists and mappings, counted as aliases expand them) a parsed YAML
#: document may hold: the package's largest file, the calibration table, holds about 2 000.
MAX_YAML_VALUES = 100_000

# libyaml's parser when PyYAML was built with it: about ten times faster
_LOADER = getattr(yaml, 'CSafeLoader', yaml.SafeLoader)

_REPR = reprlib.Repr()
_REPR.maxlevel = 2
_REPR.maxlist = _REPR.maxtuple = _REPR.maxdict = _REPR.maxset = 4
_REPR.maxstring = _REPR.maxother = 40
_REPR.maxlong = 40


class FileError(ValueError):
    """A file that cannot be used, with the reason in words (a ConfigError's base)."""


def shown(value, limit=80):
    """Return a ``repr`` of ``value`` of about ``limit`` characters, never built whole."""
    if isinstance(value, str):
        return repr(value) if len(value) <= limit else repr(value[:limit]) + '...'
    try:
        text = _REPR.repr(value)
    except Exception:  # noqa: B902 - a repr that raises is shown by its type
        text = f'<{type(value).__name__}>'
    return text if len(text) <= limit else text[:limit - 3] + '...'


def _path(name):
    return shown(str(name), 300)


def read_bounded(path, limit, what, error=FileError):
    """
    Return the text of the regular file ``path`` if it holds at most ``limit`` bytes.

    Anything else raises ``error`` (a :class:`FileError` by default) at once, naming ``what``
    and the path: a FIFO or a device is refused without reading, at most ``limit`` + 1
    bytes are ever read, and bytes that are not UTF-8 are refused.
    """
    name = str(path)
    try:
        fd = os.open(name, os.O_RDONLY | os.O_NONBLOCK | getattr(os, 'O_CLOEXEC', 0))
    except OSError as err:
        raise error(f'cannot read {what} {_path(name)}: {err.strerror}') from None
    except ValueError as err:  # a NUL byte in the path
        raise error(f'cannot read {what} {_path(name)}: {err}') from None
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise error(f'{what} {_path(name)} is not a regular file')
        os.set_blocking(fd, True)
        with os.fdopen(fd, 'rb', closefd=False) as f:
            data = f.read(limit + 1)
    except OSError as err:
        raise error(f'cannot read {what} {_path(name)}: {err.strerror}') from None
    finally:
        os.close(fd)
    if len(data) > limit:
        raise error(f'{what} {_path(name)} is larger than {limit} bytes')
    try:
        return data.decode('utf-8')
    except UnicodeDecodeError as err:
        raise error(f'{what} {_path(name)} is not UTF-8 text (byte {err.start})') from None


def count_values(data, limit):
    """
    Return how many values ``data`` holds as a tree (aliases expanded), or ``limit`` + 1.

    The walk stops as soon as it passes ``limit``, so a bomb (or a self-referencing list)
    costs at most ``limit`` steps.
    """
    count, stack = 0, [data]
    while stack:
        value = stack.pop()
        count += 1
        if count > limit:
            return count
        if isinstance(value, dict):
            stack.extend(value.keys())
            stack.extend(value.values())
        elif isinstance(value, (list, tuple)):
            stack.extend(value)
    return count


def parse_yaml(text, what, name, error=FileError, max_values=MAX_YAML_VALUES):
    """
    Return the parsed YAML ``text`` of ``what`` ``name``, or raise ``error`` saying why.

    Safe tags only; a document of more than ``max_values`` values once its aliases are
    expanded is refused.
    """
    try:
        data = yaml.load(text, Loader=_LOADER)  # noqa: S506 - a safe loader
    except yaml.YAMLError as err:
        where = getattr(err, 'problem_mark', None)
        at = f' at line {where.line + 1}, column {where.column + 1}' if where else ''
        reason = getattr(err, 'problem', None) or type(err).__name__
        raise error(f'{what} {_path(name)} is not valid YAML{at}: {reason}') from None
    except (ValueError, TypeError, OverflowError, RecursionError) as err:
        # the constructor's own: an integer of more than 4300 digits, a month 13, ...
        raise error(f'{what} {_path(name)} is not valid YAML: {str(err)[:120]}') \
            from None
    if count_values(data, max_values) > max_values:
        raise error(f'{what} {_path(name)} holds more than {max_values} values once '
                    'its YAML aliases are expanded (an alias bomb?)')
    return data
