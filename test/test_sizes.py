"""
No class over MAX_CLASS_LINES and no function over MAX_FUNCTION_LINES in the package.

Sizes are read from each module's syntax tree: a class or function counts from its ``class``
or ``def`` line to its last line, docstring and comments included; methods and nested
functions are functions. The few that were over the limits when the rule came are listed in
KNOWN_EXCEPTIONS, so that the rule holds everywhere else from now on.
"""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / 'cpg_gait'
MAX_CLASS_LINES = 350
MAX_FUNCTION_LINES = 80

#: Known exceptions to the rule, ``'module path::qualified name': lines when listed``.
#: They predate the rule and are to be split in their own time; none may be added, and an
#: entry whose definition is back under the limit must be removed (a test says so).
#: cpg_gait/ros (the node made of ports) has none.
KNOWN_EXCEPTIONS = {
    'core/pattern_generator.py::PatternGenerator': 539,
    'core/calibration.py::calibrate': 84,
    'walker/body.py::run_walk': 106,
}


def _definitions(path):
    """Yield (qualified name, kind, lines) for every class and function in ``path``."""
    def visit(node, prefix):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
                name = prefix + child.name
                kind = 'class' if isinstance(child, ast.ClassDef) else 'function'
                yield name, kind, child.end_lineno - child.lineno + 1
                yield from visit(child, name + '.')
            else:
                yield from visit(child, prefix)
    yield from visit(ast.parse(path.read_text(), str(path)), '')


def _sizes():
    """Return ``{'module::name': (kind, lines)}`` of the whole package."""
    sizes = {}
    for path in sorted(PACKAGE.rglob('*.py')):
        module = path.relative_to(PACKAGE).as_posix()
        for name, kind, lines in _definitions(path):
            sizes[f'{module}::{name}'] = (kind, lines)
    return sizes


def _too_long(sizes):
    limit = {'class': MAX_CLASS_LINES, 'function': MAX_FUNCTION_LINES}
    return {key: lines for key, (kind, lines) in sizes.items() if lines > limit[kind]}


def test_no_class_or_function_is_too_long():
    too_long = _too_long(_sizes())
    new = {key: lines for key, lines in too_long.items() if key not in KNOWN_EXCEPTIONS}
    assert not new, (f'over {MAX_CLASS_LINES} lines a class or {MAX_FUNCTION_LINES} a '
                     f'function: {new}')


def test_the_known_exceptions_are_still_exceptions():
    too_long = _too_long(_sizes())
    stale = sorted(set(KNOWN_EXCEPTIONS) - set(too_long))
    assert not stale, f'no longer over the limit (or gone): remove {stale}'


def test_the_ros_layer_has_no_exception():
    assert not [key for key in KNOWN_EXCEPTIONS if key.startswith('ros/')]


def test_the_check_sees_a_long_method(tmp_path):
    # The guard itself can fail: a method over the limit, nested in a class, is found.
    body = ''.join('        x = 1\n' for _ in range(MAX_FUNCTION_LINES))
    path = tmp_path / 'long.py'
    path.write_text(f'class A:\n    def f(self):\n{body}\n\ndef g():\n    pass\n')
    sizes = {name: (kind, lines) for name, kind, lines in _definitions(path)}
    assert sizes['A.f'] == ('function', MAX_FUNCTION_LINES + 1)
    assert _too_long(sizes) == {'A.f': MAX_FUNCTION_LINES + 1}
