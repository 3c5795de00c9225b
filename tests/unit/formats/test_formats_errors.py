"""Every kind of bad input is one FormatError naming the file and the field."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from formats_docs import demo_doc, scene_doc

from shared.engine.errors import InvalidDemonstration
from shared.formats import FormatError, read_demonstration, read_result, read_scene
from shared.formats.errors import engine_errors

Doc = dict[str, Any]


def _set(path: list[str | int], value: Any) -> Callable[[Doc], None]:
    def mutate(doc: Doc) -> None:
        target: Any = doc
        for key in path[:-1]:
            target = target[key]
        target[path[-1]] = value

    return mutate


def _delete(path: list[str | int]) -> Callable[[Doc], None]:
    def mutate(doc: Doc) -> None:
        target: Any = doc
        for key in path[:-1]:
            target = target[key]
        del target[path[-1]]

    return mutate


DEMO_CASES: list[tuple[str, Callable[[Doc], None], str]] = [
    ("no format", _delete(["format"]), 'format: missing (expected "pbd.demonstration/1")'),
    (
        "wrong format",
        _set(["format"], "pbd.scene/1"),
        'format: expected "pbd.demonstration/1", got string "pbd.scene/1"',
    ),
    (
        "far from unit quaternion",
        _set(["samples", 3, "pose"], [0.4, 0.0, 0.3, 0.0, 0.0, 0.0, 1.5]),
        "samples[3].pose: quaternion length 1.5 is not 1",
    ),
    ("one sample", _set(["samples"], demo_doc(1)["samples"]), "samples: needs at least 2"),
    ("negative radius", _set(["references", 1, "radius"], -0.1), "references[1].radius: must be"),
    ("no t", _delete(["samples", 2, "t"]), "samples[2].t: missing"),
    ("no pose", _delete(["samples", 0, "pose"]), "samples[0].pose: missing"),
    ("no name", _delete(["name"]), "name: missing"),
    ("no references", _delete(["references"]), "references: missing"),
    ("t a string", _set(["samples", 1, "t"], "0.2"), "samples[1].t: must be a number, got string"),
    ("t a boolean", _set(["samples", 1, "t"], True), "samples[1].t: must be a number"),
    ("pose too short", _set(["samples", 0, "pose"], [0.0] * 6), "samples[0].pose: must be 7"),
    ("pose an object", _set(["samples", 0, "pose"], {}), "samples[0].pose: must be an array"),
    ("pose element null", _set(["samples", 0, "pose", 1], None), "samples[0].pose[1]: must be a"),
    ("samples an object", _set(["samples"], {}), "samples: must be an array, got object"),
    ("sample a number", _set(["samples", 2], 3), "samples[2]: must be a JSON object"),
    ("gripper a string", _set(["samples", 1, "gripper"], "open"), "samples[1].gripper: must be"),
    ("gripper null", _set(["samples", 1, "gripper"], None), "samples[1].gripper: must not be null"),
    ("name empty", _set(["name"], ""), "name: must not be empty"),
    ("name a number", _set(["name"], 3), "name: must be a string, got number 3"),
    ("misspelt field", _set(["refrences"], []), "refrences: unknown field"),
    ("reference extra key", _set(["references", 0, "colour"], "red"), "references[0].colour"),
    ("reference without id", _delete(["references", 0, "id"]), "references[0].id: missing"),
    (
        "repeated reference",
        _set(["references", 1, "id"], "cup"),
        'references[1].id: "cup" is already used by references[0]',
    ),
    ("time goes back", _set(["samples", 3, "t"], 0.01), "samples[3].t: 0.01 s is before"),
    ("huge integer", _set(["samples", 3, "t"], 10**400), "samples[3].t: 1000000000000000..."),
]


def _refused(path: Path, doc: Doc, read: Callable[[Path], object]) -> tuple[Path, FormatError]:
    """Write ``doc`` to ``path`` and return the FormatError ``read`` raises for it."""
    path.write_text(json.dumps(doc), encoding="utf-8")
    with pytest.raises(FormatError) as info:
        read(path)
    return path, info.value


@pytest.mark.parametrize(
    ("label", "mutate", "expected"), DEMO_CASES, ids=[c[0] for c in DEMO_CASES]
)
def test_bad_demonstration_field(
    tmp_path: Path, label: str, mutate: Callable[[Doc], None], expected: str
) -> None:
    doc = demo_doc()
    mutate(doc)
    path, error = _refused(tmp_path / "demo.json", doc, read_demonstration)
    message = str(error)
    assert message.startswith(f"{path}: "), message
    assert expected in message
    assert "\n" not in message
    assert error.source == str(path)


TEXT_CASES: list[tuple[str, str, str]] = [
    (
        "truncated",
        '{"format": "pbd.demonstration/1",',
        "line 1 column 34: invalid JSON: Expecting property name",
    ),
    ("empty", "", "line 1 column 1: invalid JSON: Expecting value"),
    ("not an object", "[1, 2]", "document: must be a JSON object, got array of 2"),
    ("too deep", "[" * 100_000 + "]" * 100_000, "document: nested too deeply"),
]


@pytest.mark.parametrize(("label", "text", "expected"), TEXT_CASES, ids=[c[0] for c in TEXT_CASES])
def test_unreadable_json(tmp_path: Path, label: str, text: str, expected: str) -> None:
    path = tmp_path / "demo.json"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(FormatError) as info:
        read_demonstration(path)
    assert str(info.value).startswith(f"{path}: {expected}")


@pytest.mark.parametrize(
    ("literal", "field"),
    [
        ("NaN", "samples[1].pose[0]"),
        ("Infinity", "samples[1].pose[0]"),
        ("-Infinity", "samples[1].pose[0]"),
        ("1e999", "samples[1].pose[0]"),
    ],
)
def test_non_finite_numbers_are_refused_with_their_path(
    tmp_path: Path, literal: str, field: str
) -> None:
    doc = demo_doc()
    doc["samples"][1]["pose"][0] = 12345.5  # a marker to replace in the text
    path = tmp_path / "demo.json"
    path.write_text(json.dumps(doc).replace("12345.5", literal), encoding="utf-8")
    with pytest.raises(FormatError) as info:
        read_demonstration(path)
    assert str(info.value) == f"{path}: {field}: {literal} is not allowed; numbers must be finite"


def test_integer_too_long_for_python_is_a_format_error(tmp_path: Path) -> None:
    # Python's int() refuses over 4300 digits with a plain ValueError; it must not leak.
    path = tmp_path / "demo.json"
    text = json.dumps(demo_doc()).replace('"t": 0.0', '"t": 1' + "0" * 5000, 1)
    path.write_text(text, encoding="utf-8")
    with pytest.raises(FormatError) as info:
        read_demonstration(path)
    assert str(info.value) == (
        f"{path}: samples[0].t: 1000000000000000... is not allowed; numbers must be finite"
    )


def test_non_finite_number_in_an_extra_field_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "demo.json"
    doc = demo_doc()
    doc["samples"][2]["force"] = [0.0, float("nan")]
    path.write_text(json.dumps(doc), encoding="utf-8")  # Python writes NaN; we must not read it
    with pytest.raises(FormatError, match=r"samples\[2\]\.force\[1\]: NaN is not allowed"):
        read_demonstration(path)


def test_repeated_key_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "demo.json"
    text = json.dumps(demo_doc()).replace('"gripper": 0.0}', '"gripper": 0.0, "t": 9.0}', 1)
    path.write_text(text, encoding="utf-8")
    with pytest.raises(FormatError) as info:
        read_demonstration(path)
    assert str(info.value) == f'{path}: samples[0]: key "t" appears more than once'


def test_missing_file(tmp_path: Path) -> None:
    path = tmp_path / "nowhere.json"
    with pytest.raises(FormatError) as info:
        read_demonstration(path)
    assert str(info.value) == f"{path}: file: no such file"


def test_directory_and_binary_files(tmp_path: Path) -> None:
    with pytest.raises(FormatError, match="file: is a directory"):
        read_scene(tmp_path)
    binary = tmp_path / "scene.json"
    binary.write_bytes(b'{"format": "\xff"}')
    with pytest.raises(FormatError, match="file: not UTF-8 text"):
        read_scene(binary)


SCENE_CASES: list[tuple[str, Callable[[Doc], None], str]] = [
    ("wrong format", _set(["format"], "pbd.demonstration/1"), 'format: expected "pbd.scene/1"'),
    ("no references", _delete(["references"]), "references: missing"),
    (
        "bad start quaternion",
        _set(["robot_start"], [0.4, 0.0, 0.3, 0.0, 0.0, 0.0, 0.5]),
        "robot_start: quaternion length 0.5 is not 1",
    ),
    ("start null", _set(["robot_start"], None), "robot_start: must not be null"),
    ("negative obstacle", _set(["obstacles", 0, "radius"], -1), "obstacles[0].radius: must be"),
    ("obstacle is a reference", _set(["obstacles", 0, "id"], "cup"), "obstacles[0].id: "),
    ("misspelt field", _set(["robot_strat"], [0.0] * 7), "robot_strat: unknown field"),
]


@pytest.mark.parametrize(
    ("label", "mutate", "expected"), SCENE_CASES, ids=[c[0] for c in SCENE_CASES]
)
def test_bad_scene_field(
    tmp_path: Path, label: str, mutate: Callable[[Doc], None], expected: str
) -> None:
    doc = scene_doc()
    mutate(doc)
    path, error = _refused(tmp_path / "scene.json", doc, read_scene)
    assert str(error).startswith(f"{path}: ")
    assert expected in str(error)


def test_result_without_stats(tmp_path: Path) -> None:
    path = tmp_path / "result.json"
    path.write_text(json.dumps(demo_doc()), encoding="utf-8")
    with pytest.raises(FormatError) as info:
        read_result(path)
    assert str(info.value) == f"{path}: stats: missing"


def test_result_with_a_bad_stat(tmp_path: Path) -> None:
    doc = demo_doc()
    doc["stats"] = {
        "iterations": 3.5,
        "converged": True,
        "energy": 0.0,
        "residual": 0.0,
        "seconds": 0.1,
        "min_clearance": None,
    }
    path = tmp_path / "result.json"
    path.write_text(json.dumps(doc), encoding="utf-8")
    with pytest.raises(FormatError, match=r"stats\.iterations: must be an integer"):
        read_result(path)


def test_engine_errors_are_reraised_with_the_file_name() -> None:
    with pytest.raises(FormatError) as info, engine_errors("demo.json"):
        raise InvalidDemonstration("demonstration 'x': sample 3 goes back in time")
    assert str(info.value) == "demo.json: demonstration 'x': sample 3 goes back in time"
    assert isinstance(info.value.__cause__, InvalidDemonstration)


def test_messages_are_one_line_even_with_newlines_in_values(tmp_path: Path) -> None:
    doc = demo_doc()
    doc["name"] = ["multi\nline"]
    path = tmp_path / "demo.json"
    path.write_text(json.dumps(doc), encoding="utf-8")
    with pytest.raises(FormatError) as info:
        read_demonstration(path)
    assert "\n" not in str(info.value)
    assert FormatError("a.json", "f", "two\nlines").what == "two lines"
