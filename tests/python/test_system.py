"""QuadFormationSystem.ssp, the formation as an SSP 1.0 system, against the Python master's
wiring (composition.py), which test_composition.py shows reproduces QuadFormation.fmu bit for
bit.

The oracle of the wiring is composition.py: the SSD must name the same instances in the same
evaluation order, the same connections entry by entry, the same per-instance parameters (the
slots read from QuadFormation.fmu at t = 0) and the very FMU files build-fmu wrote. The oracle
of the file's form is the SSP 1.0 XML schema fmpy ships (fmpy/ssp/schema), checked with lxml,
and fmpy's own SSD reader. These can fail: a missing, extra or misdirected connection, a wrong
slot or vehicle number, a resource that is not the built FMU, or an element out of the
schema's order.
"""

import zipfile
from pathlib import Path

import fmpy
import pytest
from fmpy.ssp.ssd import read_ssd
from lxml import etree

from composition import connections, evaluation_order, instance_parameters
from test_composition import formation_run

VEHICLES = 3
NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon"}
MODEL = {"controller": "QuadController", "plant": "QuadPlant", "wind": "QuadWind"}


@pytest.fixture(scope="module")
def ssp(fmu_dir):
    path = fmu_dir / "QuadFormationSystem.ssp"
    assert path.is_file(), f"{path} is missing"
    return path


@pytest.fixture(scope="module")
def ssd_root(ssp):
    with zipfile.ZipFile(ssp) as z:
        return etree.fromstring(z.read("SystemStructure.ssd"))


def test_ssd_is_valid_ssp_1_0(ssp, ssd_root):
    schema_dir = Path(fmpy.__file__).parent / "ssp" / "schema"
    schema = etree.XMLSchema(etree.parse(str(schema_dir / "SystemStructureDescription.xsd")))
    ok = schema.validate(ssd_root)
    assert ok, "\n".join(str(e) for e in schema.error_log)
    assert ssd_root.get("version") == "1.0"
    # fmpy's reader (it validates too) sees the seven components and the wiring.
    s = read_ssd(str(ssp), validate=True)
    assert len(s.system.elements) == 2 * VEHICLES + 1


def test_components_are_in_evaluation_order_and_reference_the_built_fmus(fmu_dir, ssp, ssd_root):
    comps = ssd_root.findall("ssd:System/ssd:Elements/ssd:Component", NS)
    assert [c.get("name") for c in comps] == evaluation_order(VEHICLES)
    with zipfile.ZipFile(ssp) as z:
        for c in comps:
            model = MODEL[c.get("name").rstrip("0123456789")]
            assert c.get("source") == f"resources/{model}.fmu"
            assert c.get("type") == "application/x-fmu-sharedlibrary"
            assert z.read(c.get("source")) == (fmu_dir / f"{model}.fmu").read_bytes()


def test_connections_are_the_masters_wiring(ssd_root):
    got = [(c.get("startElement"), c.get("startConnector"), c.get("endElement"),
            c.get("endConnector"))
           for c in ssd_root.findall("ssd:System/ssd:Connections/ssd:Connection", NS)]
    want = connections(VEHICLES)
    assert len(got) == len(set(got)), "a connection is listed twice"
    assert sorted(got) == sorted(want)
    # Every input is fed once; every connector a connection names is declared with its kind.
    ends = [(e, v) for _, _, e, v in got]
    assert len(ends) == len(set(ends))
    declared = {(comp.get("name"), k.get("name")): k.get("kind")
                for comp in ssd_root.findall("ssd:System/ssd:Elements/ssd:Component", NS)
                for k in comp.findall("ssd:Connectors/ssd:Connector", NS)}
    for s, so, e, ei in got:
        assert declared[(s, so)] == "output"
        assert declared[(e, ei)] == "input"
    assert len(declared) == len({(s, so) for s, so, _, _ in got} | set(ends))


def test_parameter_bindings_are_the_masters(formation, ssd_root):
    _, slots, _ = formation_run(formation, {}, 0.0, 1e-3)
    want = instance_parameters(VEHICLES, slots)
    for comp in ssd_root.findall("ssd:System/ssd:Elements/ssd:Component", NS):
        got = {}
        for p in comp.findall("ssd:ParameterBindings/ssd:ParameterBinding/ssd:ParameterValues/"
                              "ssv:ParameterSet/ssv:Parameters/ssv:Parameter", NS):
            (v,) = list(p)
            kind, value = etree.QName(v).localname, v.get("value")
            got[p.get("name")] = {"Integer": int, "Real": float,
                                  "Boolean": lambda s: s == "true"}[kind](value)
        assert got == want.get(comp.get("name"), {}), comp.get("name")
