"""Every public function and class documents every parameter (numpydoc), numbers with their units.

Covered: the names in ``fastrail.__all__`` and ``fastrail.plot.__all__``, the hybrid's classes, and
the public methods those classes define. A class's parameters are its constructor's (the fields
of the dataclasses). A parameter documented as a float, an array or a sequence of numbers must
give its unit in brackets (``[m/s]``, ``[-]`` for a pure number).
"""

import inspect
import re

import pytest

import fastrail
import fastrail.plot

HEADER = re.compile(r"^(\w[\w ]*)\n-{3,}\s*$", re.M)
ENTRY = re.compile(r"^(\*{0,2}\w+(?:\s*,\s*\*{0,2}\w+)*)(?:\s*:\s*(.*))?$")
UNIT = re.compile(r"\[[^\]]+\]")
NUMERIC = re.compile(r"\b(float|ndarray|array|sequence of float)\b")


def parameters_section(doc):
    """{name: (type, description)} of the docstring's Parameters section."""
    doc = inspect.cleandoc(doc or "")
    heads = list(HEADER.finditer(doc))
    for i, h in enumerate(heads):
        if h.group(1).strip() == "Parameters":
            end = heads[i + 1].start() if i + 1 < len(heads) else len(doc)
            body = doc[h.end():end]
            break
    else:
        return {}
    out, current = {}, None
    for line in body.splitlines():
        if not line.strip():
            continue
        if not line.startswith(" "):
            m = ENTRY.match(line.strip())
            assert m, f"cannot read the parameter line {line!r}"
            names = [n.strip().lstrip("*") for n in m.group(1).split(",")]
            current = (m.group(2) or "", [])
            for n in names:
                out[n] = current
        elif current is not None:
            current[1].append(line.strip())
    return {k: (t, " ".join(d)) for k, (t, d) in out.items()}


def signature_parameters(obj):
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):
        return None
    return [p.name for p in sig.parameters.values() if p.name not in ("self", "cls")]


def public_objects():
    seen = {}
    for module in (fastrail, fastrail.plot):
        for name in module.__all__:
            obj = getattr(module, name)
            if inspect.isclass(obj) or inspect.isfunction(obj):
                seen[f"{module.__name__}.{name}"] = obj
    for name in ("HybridVehicle", "MotorGenerator", "Battery"):
        obj = getattr(fastrail, name)
        if all(o is not obj for o in seen.values()):
            seen[f"fastrail.hybrid.{name}"] = obj
    out = dict(seen)
    for qual, obj in seen.items():
        if not inspect.isclass(obj):
            continue
        for name, member in vars(obj).items():
            if name.startswith("_"):
                continue
            if isinstance(member, (classmethod, staticmethod)):
                member = member.__func__
            if inspect.isfunction(member):
                out[f"{qual}.{name}"] = member
    return out


OBJECTS = public_objects()


def own_parameters(obj):
    """The parameters to document, or None where the constructor is inherited from a builtin."""
    if inspect.isclass(obj) and "__init__" not in vars(obj) and not hasattr(obj, "__dataclass_fields__"):
        return None
    return signature_parameters(obj)


@pytest.mark.parametrize("qualname", sorted(OBJECTS))
def test_every_parameter_documented_with_units(qualname):
    obj = OBJECTS[qualname]
    doc = inspect.getdoc(obj)
    assert doc and doc.strip(), f"{qualname} has no docstring"
    params = own_parameters(obj)
    if not params:
        return
    documented = parameters_section(obj.__doc__)
    missing = [p for p in params if p not in documented]
    assert not missing, f"{qualname}: the Parameters section does not document {', '.join(missing)}"
    stale = [p for p in documented if p not in params]
    assert not stale, f"{qualname}: the Parameters section documents {', '.join(stale)}, which it does not take"
    no_unit = [p for p in params if NUMERIC.search(documented[p][0]) and not UNIT.search(" ".join(documented[p]))]
    assert not no_unit, f"{qualname}: give the unit in brackets for {', '.join(no_unit)}"


def test_the_checker_reads_numpydoc():
    doc = """Summary.

    Parameters
    ----------
    a, b : float
        Lengths [m].
    **changes
        Fields.

    Returns
    -------
    float
    """
    got = parameters_section(doc)
    assert set(got) == {"a", "b", "changes"}
    assert got["a"] == ("float", "Lengths [m].")
    assert len(OBJECTS) > 40


def test_nomenclature_lists_the_kernel_parameters():
    """docs/nomenclature.md carries the table generated from the one parameter declaration."""
    from pathlib import Path

    from fastrail.kernels.params import parameter_table

    text = (Path(__file__).resolve().parent.parent / "docs" / "nomenclature.md").read_text()
    assert parameter_table() in text
