"""File formats of the project: demonstrations, scenes and adapted results as JSON, CSV import.

Every reader raises :class:`FormatError` (a :class:`ValueError`) on bad input, with a one-line
message ``<file>: <field>: <what>``; every writer writes floats so that they read back exactly.
The formats are described, with examples, in docs/formats.md.
"""

from .csv_io import POSE_COLUMNS, read_csv_demonstration, read_references
from .demonstration import (
    DEMONSTRATION_FORMAT,
    demonstration_to_json,
    dumps_demonstration,
    loads_demonstration,
    parse_demonstration,
    read_demonstration,
    write_demonstration,
)
from .errors import FormatError
from .result import (
    dumps_result,
    loads_result,
    parse_result,
    read_result,
    result_to_json,
    stats_to_json,
    write_result,
)
from .scene import (
    SCENE_FORMAT,
    dumps_scene,
    loads_scene,
    parse_scene,
    read_scene,
    scene_to_json,
    write_scene,
)

__all__ = [
    "DEMONSTRATION_FORMAT",
    "POSE_COLUMNS",
    "SCENE_FORMAT",
    "FormatError",
    "demonstration_to_json",
    "dumps_demonstration",
    "dumps_result",
    "dumps_scene",
    "loads_demonstration",
    "loads_result",
    "loads_scene",
    "parse_demonstration",
    "parse_result",
    "parse_scene",
    "read_csv_demonstration",
    "read_demonstration",
    "read_references",
    "read_result",
    "read_scene",
    "result_to_json",
    "scene_to_json",
    "stats_to_json",
    "write_demonstration",
    "write_result",
    "write_scene",
]
