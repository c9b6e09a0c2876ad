"""Every public function, class and method of steerpath has a docstring that names each
of its arguments (python-control style).

Rules (kept simple and strict):

- Public modules: every module in ``src/steerpath/`` whose name does not start with ``_``.
- Public objects: functions and classes whose ``__module__`` is that module and whose names do
  not start with ``_``; on such a class, every method, static/class method and property in the
  class's own ``__dict__`` whose name does not start with ``_``.
- Each must have its own, non-empty docstring (``__doc__``, not one inherited through
  ``inspect.getdoc``; the signature line that dataclasses and NamedTuples generate when a class
  has no docstring does not count).
- Each parameter (not self/cls, not ``*args``/``**kwargs``) must appear in the docstring as a
  whole word (``\\bname\\b``). For a class's constructor the class docstring and the
  ``__init__``/``__new__`` docstring both count. A subclass that does not define its constructor
  itself may leave its arguments to the class in its MRO that does (e.g. "Arguments as
  :class:`Base`"): that class's docstrings count too.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib
import inspect
import pathlib
import pkgutil
import re
import types
from typing import NamedTuple

import pytest

import steerpath

SKIP_PARAMS = {"self", "cls"}


def public_modules() -> list[types.ModuleType]:
    """Import and return every public module of the steerpath package."""
    names = sorted(m.name for m in pkgutil.walk_packages(steerpath.__path__, "steerpath.")
                   if not m.name.rpartition(".")[2].startswith("_"))
    return [importlib.import_module(name) for name in names]


def own_doc(obj) -> str:
    """The object's own docstring ('' if none); a class's generated signature line is ignored."""
    doc = obj.__doc__ if isinstance(obj.__doc__, str) else ""
    if inspect.isclass(obj):
        first, _, rest = doc.strip().partition("\n")
        if not rest and first.startswith(f"{obj.__name__}(") and first.endswith(")"):
            return ""  # dataclasses / namedtuples write "Name(field, ...)" when there is no docstring
    return doc.strip()


def named_params(func) -> list[str]:
    """Parameters of func that a docstring must name: not self/cls, not *args/**kwargs."""
    try:
        sig = inspect.signature(func)
    except (TypeError, ValueError):  # builtins without a signature
        return []
    return [
        p.name
        for p in sig.parameters.values()
        if p.name not in SKIP_PARAMS and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)
    ]


def missing_in(doc: str, params: list[str]) -> list[str]:
    """The params not named as whole words in doc."""
    return [p for p in params if not re.search(rf"\b{re.escape(p)}\b", doc)]


def constructor_owner(cls: type) -> tuple[type, object] | None:
    """The class in cls's MRO that defines its constructor, and that constructor.

    ``__init__`` is looked for first, then ``__new__`` (NamedTuples). None when the constructor
    comes from outside cls's own package (object, Exception, Enum, Protocol ...): its arguments
    are not the package's to document.
    """
    package = cls.__module__.split(".")[0]
    for attr in ("__init__", "__new__"):
        for klass in cls.__mro__:
            if attr in vars(klass):
                ctor = vars(klass)[attr]
                # (an Enum's class holds enum's own __new__: not the package's either)
                defined = getattr(ctor, "__module__", None) or klass.__module__
                if klass.__module__.split(".")[0] != package or defined.split(".")[0] != package:
                    break
                return klass, ctor
    return None


def check_function(where: str, func) -> list[str]:
    """Problems with one function or method: no docstring, or unnamed parameters."""
    doc = own_doc(func)
    if not doc:
        return [f"{where}: no docstring"]
    return [f"{where}({p}): not in docstring" for p in missing_in(doc, named_params(func))]


def check_class(where: str, cls: type) -> list[str]:
    """Problems with a class: its docstring, its constructor's arguments, its public methods."""
    problems = []
    doc = own_doc(cls)
    if not doc:
        problems.append(f"{where}: no docstring")
    owner = constructor_owner(cls)
    if owner is not None:
        klass, ctor = owner
        docs = [doc]
        if klass is cls:
            docs.append(own_doc(ctor))
        else:  # inherited constructor: the defining class documents it
            docs += [own_doc(klass), own_doc(ctor)]
        for p in missing_in("\n".join(docs), named_params(cls)):  # the bound signature: no self/_cls
            problems.append(f"{where}({p}): not in class or constructor docstring")
    for name, member in vars(cls).items():
        if name.startswith("_"):
            continue
        if isinstance(member, (staticmethod, classmethod)):
            member = member.__func__
        if isinstance(member, (property, functools.cached_property)):
            if not own_doc(member):
                problems.append(f"{where}.{name}: no docstring (property)")
        elif inspect.isfunction(member):
            problems += check_function(f"{where}.{name}", member)
    return problems


def check_module(module: types.ModuleType, defined_in: str | None = None) -> list[str]:
    """Every problem with the public functions and classes of module: those whose ``__module__``
    is defined_in (default: the module's own name)."""
    defined_in = module.__name__ if defined_in is None else defined_in
    problems = []
    for name, obj in vars(module).items():
        if name.startswith("_") or getattr(obj, "__module__", None) != defined_in:
            continue
        where = f"{module.__name__}.{name}"
        if inspect.isclass(obj):
            problems += check_class(where, obj)
        elif inspect.isfunction(obj):
            problems += check_function(where, obj)
    return problems


# --- the package ----------------------------------------------------------------------------


def test_public_modules_found():
    # every steerpath/**/*.py not starting with "_", and every subpackage, listed from the file system
    root = pathlib.Path(steerpath.__file__).parent
    files = {".".join(p.relative_to(root).with_suffix("").parts) for p in root.rglob("*.py")
             if not p.stem.startswith("_")}
    files |= {".".join(p.parent.relative_to(root).parts) for p in root.rglob("__init__.py") if p.parent != root}
    assert {m.__name__ for m in public_modules()} == {f"steerpath.{f}" for f in files}
    assert {"follower", "paths", "sim", "errors", "baselines"} <= files


def test_every_public_argument_is_documented():
    problems = [p for module in public_modules() for p in check_module(module)]
    assert not problems, f"{len(problems)} documentation problems:\n" + "\n".join(problems)


# --- the checker itself, on deliberately (un)documented samples ---------------------------------


def _documented(speed: float, *args, radius: float = 1.0, **kwargs) -> float:
    """Scale speed [m/s] by radius [m]."""
    return speed * radius


def _undocumented_arg(speed: float, accel: float) -> float:
    """Return speed [m/s]; the accelerations argument is a different word."""
    return speed + accel


def _no_doc(x):
    return x


def _substring_only(ax, path):
    """Draw on axes with a pathname."""


@dataclasses.dataclass
class _NoDocData:
    width: float


@dataclasses.dataclass
class _FieldsData:
    """A box: width and height [m]."""

    width: float
    height: float


class _Tuple(NamedTuple):
    """A pair: first [m]."""

    first: float
    second: float


class _Base:
    """Base of the samples.

    Args:
        gain: feedback gain [1/s].
    """

    def __init__(self, gain: float, horizon: float):
        """horizon: look-ahead [s]."""
        self.gain = gain

    def step(self, dt: float) -> None:
        """Advance by dt [s]."""

    def tick(self, dt: float) -> None:
        """Advance one period."""

    @property
    def value(self) -> float:
        return self.gain

    @staticmethod
    def make(rate: float) -> "_Base":
        """A base at rate."""
        return _Base(rate, 0.0)

    @classmethod
    def build(cls, gain: float) -> "_Base":
        """A base at the given speed."""
        return cls(1.0, 0.0)

    @functools.cached_property
    def cached(self) -> float:
        return 1.0


class _Inherits(_Base):
    """Arguments as :class:`_Base`."""

    def step(self, dt: float) -> None:
        # an override without its own docstring is reported
        pass


class _Redefines(_Base):
    """Arguments as :class:`_Base` (but this class has its own constructor)."""

    def __init__(self, gain: float, horizon: float):
        super().__init__(gain, horizon)


def _sample_module() -> types.ModuleType:
    module = types.ModuleType("sample_mod")
    for name, obj in {
        "documented": _documented, "undocumented_arg": _undocumented_arg, "no_doc": _no_doc,
        "substring_only": _substring_only, "NoDocData": _NoDocData, "FieldsData": _FieldsData,
        "Tuple": _Tuple, "Base": _Base, "Inherits": _Inherits, "Redefines": _Redefines,
    }.items():
        setattr(module, name, obj)
    module._private = _no_doc
    module.imported = pytest.approx  # defined elsewhere: not this module's to check
    return module


def test_checker_reports_each_undocumented_argument():
    problems = check_module(_sample_module(), defined_in=__name__)
    assert sorted(problems) == sorted([
        "sample_mod.undocumented_arg(accel): not in docstring",  # "accelerations" does not name accel
        "sample_mod.no_doc: no docstring",
        "sample_mod.substring_only(ax): not in docstring",  # "axes" does not name ax
        "sample_mod.substring_only(path): not in docstring",  # nor "pathname" path
        "sample_mod.NoDocData: no docstring",  # the generated "_NoDocData(width: float)" is none
        "sample_mod.NoDocData(width): not in class or constructor docstring",
        "sample_mod.Tuple(second): not in class or constructor docstring",
        "sample_mod.Base.tick(dt): not in docstring",
        "sample_mod.Base.value: no docstring (property)",
        "sample_mod.Base.cached: no docstring (property)",
        "sample_mod.Base.build(gain): not in docstring",  # a classmethod, cls skipped
        "sample_mod.Inherits.step: no docstring",  # an override needs its own docstring
        # an own constructor: "Arguments as :class:`_Base`" does not count
        "sample_mod.Redefines(gain): not in class or constructor docstring",
        "sample_mod.Redefines(horizon): not in class or constructor docstring",
    ])
    # accepted: documented (speed, radius; *args/**kwargs skipped), FieldsData, Tuple(first),
    # Base(gain) from the class and Base(horizon) from __init__, Inherits (inherited constructor:
    # _Base documents it), Base.step, Base.make (staticmethod), _private and imported (skipped).


def test_checker_fails_on_an_undocumented_function():
    def undocumented(robot, path):
        """Follow the path."""

    module = types.ModuleType("sample_mod2")
    module.undocumented = undocumented
    assert check_module(module, defined_in=__name__) == ["sample_mod2.undocumented(robot): not in docstring"]
    with pytest.raises(AssertionError, match=r"undocumented\(robot\)"):
        problems = check_module(module, defined_in=__name__)
        assert not problems, "\n".join(problems)
