"""Safe module and class names for exported blocks."""

import keyword

import pytest

from vm_studio.export import naming


@pytest.mark.parametrize(
    ("muscle", "module", "cls"),
    [
        ("biceps_long", "biceps_long", "BicepsLong"),
        ("Biceps brachii (long head)", "biceps_brachii_long_head", "BicepsBrachiiLongHead"),
        ("  tibialis   anterior  ", "tibialis_anterior", "TibialisAnterior"),
        ("Flexor hallucis – longus", "flexor_hallucis_longus", "FlexorHallucisLongus"),
        ("Müller's muscle", "muller_s_muscle", "MullerSMuscle"),
        ("Straße", "strasse", "Strasse"),
        ("Œsophagus", "oesophagus", "Oesophagus"),
        ("日本", "u65e5_u672c", "U65e5U672c"),
        ("Δ", "u0394", "U0394"),
        ("2nd lumbrical", "m_2nd_lumbrical", "M_2ndLumbrical"),
        ("class", "class_", "Class"),
        ("match", "match_", "Match"),  # soft keyword
        ("None", "none", "None_"),
        ("True", "true", "True_"),
        ("", "muscle", "Muscle"),
        ("!!!", "muscle", "Muscle"),
        ("__init__", "init", "Init"),
        ("_vm_core", "vm_core", "VmCore"),
        ("blocks", "blocks_", "Blocks"),
        ("get block", "get_block_", "GetBlock"),
        ("vm studio manifest", "vm_studio_manifest_", "VmStudioManifest"),
    ],
)
def test_names(muscle, module, cls):
    assert naming.module_name(muscle) == module
    assert naming.class_name(muscle) == cls
    assert module.isidentifier() and cls.isidentifier()
    assert not keyword.iskeyword(module) and not keyword.iskeyword(cls)


def test_reserved_names_never_produced():
    for reserved in naming.RESERVED_MODULE_NAMES:
        assert naming.module_name(reserved) not in naming.RESERVED_MODULE_NAMES
    for reserved in naming.RESERVED_CLASS_NAMES:
        assert naming.class_name(reserved) not in naming.RESERVED_CLASS_NAMES


def test_class_names_distinct_for_distinct_modules():
    # A word starting with a digit keeps its underscore, so these stay different.
    names = ["a 1b", "a1b", "ab c", "a bc", "a b c", "abc"]
    modules = [naming.module_name(n) for n in names]
    classes = [naming.class_name(n) for n in names]
    assert len(set(modules)) == len(names)
    assert len(set(classes)) == len(names)


def test_deterministic():
    assert naming.module_name("Biceps long") == naming.module_name("Biceps long")


def test_find_clashes():
    clashes = naming.find_clashes(["Biceps long", "biceps_long", "triceps", "Triceps!", "deltoid"])
    assert clashes == {"biceps_long": ["Biceps long", "biceps_long"], "triceps": ["triceps", "Triceps!"]}
    assert naming.find_clashes(["a", "b"]) == {}


@pytest.mark.parametrize(
    "muscle", ["Biceps long", "class", "2nd lumbrical", "None", "blocks", "日本", "__init__", "x_", "a 1b"]
)
def test_idempotent(muscle):
    """Names derived from a module name are the module's own (the FMU exporter relies on this)."""
    module = naming.module_name(muscle)
    assert naming.module_name(module) == module
    assert naming.class_name(module) == naming.class_name(muscle)
