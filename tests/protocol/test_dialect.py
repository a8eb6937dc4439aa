"""The generated module is what the shipped XML gives, and the XML documents every field."""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from pathlib import Path

from gcs_rv.protocol import RendezvousState, dialect, load_dialect

# Fields that are identifiers, counters, flags or enums, and so carry no unit.
UNITLESS = {
    "list_seq",
    "rover_id",
    "page",
    "page_count",
    "count",
    "neighbour_id",
    "seq",
    "origin",
    "safe",
    "state",
    "target_id",
    "parent_id",
    "leader_id",
    "depth",
    "weight",
}


def test_mavlink20_is_set_before_pymavlink_is_used() -> None:
    assert os.environ["MAVLINK20"] == "1"
    assert load_dialect().WIRE_PROTOCOL_VERSION == "2.0"


def test_regenerating_from_the_xml_gives_the_module_in_use(tmp_path: Path) -> None:
    module_file = load_dialect().__file__
    assert module_file is not None
    fresh = tmp_path / "gcsrv.py"
    dialect.generate(fresh)
    assert fresh.read_bytes() == Path(module_file).read_bytes()
    assert Path(module_file).name == f"gcsrv_{dialect.fingerprint()}.py"


def test_a_changed_xml_changes_the_fingerprint(tmp_path: Path) -> None:
    changed = tmp_path / "gcsrv.xml"
    changed.write_bytes(dialect.XML_PATH.read_bytes().replace(b"<version>1", b"<version>2"))
    assert dialect.fingerprint(changed) != dialect.fingerprint()
    assert [p.name for p in dialect.xml_inputs()][:2] == ["gcsrv.xml", "ardupilotmega.xml"]


def test_our_messages_use_ids_45000_to_45099_and_include_ardupilotmega() -> None:
    mod = load_dialect()
    ours = {
        cls.msgname: msg_id
        for msg_id, cls in mod.mavlink_map.items()
        if cls.msgname.startswith("GCSRV_")
    }
    assert ours == {
        "GCSRV_NEIGHBOUR_LIST": 45000,
        "GCSRV_OBSTACLE_STATE": 45001,
        "GCSRV_LINK_STATE": 45002,
        "GCSRV_RENDEZVOUS_STATUS": 45003,
    }
    assert mod.MAVLINK_MSG_ID_HEARTBEAT == 0
    assert mod.enums["ROVER_MODE"][15].name == "ROVER_MODE_GUIDED"
    assert all(cls.unpacker.size <= 255 for cls in mod.mavlink_map.values())


def test_every_field_is_documented_with_its_unit() -> None:
    root = ET.parse(dialect.XML_PATH).getroot()
    fields = root.findall("./messages/message/field")
    assert len(fields) > 20
    for f in fields:
        assert (f.text or "").strip(), f"{f.get('name')} has no description"
        if f.get("name") not in UNITLESS:
            assert f.get("units"), f"{f.get('name')} has no units"


def test_python_enum_mirrors_the_xml_enum() -> None:
    entries = load_dialect().enums["GCSRV_RENDEZVOUS_STATE"]
    names = {value: e.name for value, e in entries.items() if not e.name.endswith("_ENUM_END")}
    assert names == {s.value: f"GCSRV_RENDEZVOUS_STATE_{s.name}" for s in RendezvousState}
