"""Every size limit of the contract in one place, each with the reason for its value.

A peer on the network may send anything; these limits bound what one message can cost a reader
(memory, CPU, time under a service's lock) before it is refused. Each value leaves a wide margin
over what the system itself sends, so that no valid message of an earlier release is refused.
:mod:`shared.contract.codec` applies the byte and structure limits while unpacking (msgpack
stops at the header of an over-long array, map or string, before building anything);
:mod:`shared.contract.fields` applies the per-field ones and names the field.
"""

from __future__ import annotations

#: Largest payload of a message that carries samples (a demonstration, a trajectory, the
#: catalogue) [bytes]: a MAX_SAMPLES-sample trajectory is 56 MB of poses, with room for times.
MAX_PAYLOAD = 64 * 1024 * 1024

#: Largest payload of any other message (scenes, states, statuses, requests) [bytes]: a scene of
#: MAX_REFERENCES references and MAX_OBSTACLES obstacles with ids of MAX_ID characters is
#: ~0.3 MB; a bigger one is not a scene but an attempt to make the reader build objects.
MAX_SMALL_PAYLOAD = 1024 * 1024

#: Most samples of a trajectory or demonstration (≈ 2.8 h at 100 Hz); bounds memory on decode.
MAX_SAMPLES = 1_000_000

#: Most references of a scene, a demonstration or a teach request, and most observations of a
#: camera frame: a marker dictionary holds at most a few hundred markers (DICT_4X4_250 …).
MAX_REFERENCES = 256

#: Most obstacles of a scene: every obstacle adds a column to the n × m collision test of each
#: simulation step. With 256 the example (291 samples) took ~0.15 s to apply a scene and
#: ~2.3 ms per step (0.8 ms without obstacles); 50,000 blocked the engine for ~31 s.
MAX_OBSTACLES = 256

#: Most joints of a robot state: real arms have 6–7, mobile manipulators with a torso ~20.
MAX_JOINTS = 64

#: Most distinct error kinds in a status's ``errors`` count: the services use about ten.
MAX_ERROR_KINDS = 64

#: Longest string field [characters] (free text: states, messages, backends).
MAX_STRING = 4096

#: Longest demonstration name [characters]: a key the operator types, reads and exports as a
#: file name; 128 leave room for dates and versions in it and fit any file system.
MAX_NAME = 128

#: Longest reference or obstacle id [characters]: ids label markers and objects on screens.
MAX_ID = 128

#: Largest integer of any field (versions, sequence numbers, counts): int64, the range of
#: SQLite's INTEGER, NumPy's default integer and Rerun's sequence timelines; a larger one
#: (msgpack carries up to 2**64 − 1) would overflow in the store or the recording.
MAX_INT = 2**63 - 1

#: Longest msgpack string [bytes]: MAX_STRING characters of at most 4 bytes each in UTF-8.
MAX_STRING_BYTES = 4 * MAX_STRING

#: Most entries of one msgpack map: a message body has a dozen fields, an ``extras`` record a
#: few columns of a CSV file.
MAX_MAP_ENTRIES = 4096

#: Most elements of one msgpack array: ``extras`` has one record per sample.
MAX_ARRAY_ENTRIES = MAX_SAMPLES

#: Most arrays and maps a message without samples may hold: a full scene has ~520 (a map per
#: object); refusing at the limit keeps a 1 MB payload of empty arrays from building a million
#: Python lists.
MAX_CONTAINERS = 4096

#: Most arrays and maps a message with samples may hold: one ``extras`` record per sample with
#: one nested value each. At this limit a 50 MB payload of nested empty arrays costs 2–6 s of
#: CPU (two busy cores) and ~0.25 GB before it is refused; unlimited, it cost 60 s and 3.8 GB.
MAX_SAMPLE_CONTAINERS = 2 * MAX_SAMPLES + MAX_CONTAINERS

#: Deepest nesting of plain data (``extras`` values) [levels]: records are flat CSV columns;
#: msgpack itself refuses any payload nested deeper than ~1,000 levels.
MAX_DEPTH = 16
