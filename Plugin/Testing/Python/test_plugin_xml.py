"""The plugin's server-manager XML agrees with the mapper: every property maps onto the
setter of the same name on the mapper and on the representation, its range and default
equal shadowless.core.parameter_specs() (the table of Rendering/Core/shadowless/Limits.h)
and the mapper's own clamps and defaults, enumerations are shadowless.core.enum_specs()
(the tables of Rendering/Core/shadowless/Enums.h) and the mapper's constants, and each
property has its documentation. A drift in any copy fails here.

Usage: python3 test_plugin_xml.py <ShadowlessVolume.xml> <vtkAmbientFieldVolumeRepresentation.h>
(PYTHONPATH must reach the built shadowless package; no display needed.)
"""
import math
import re
import sys
import xml.etree.ElementTree as ET

import shadowless
import shadowless.core

xml_path, rep_header = sys.argv[1], sys.argv[2]
errors = []


def check(cond, message):
    if not cond:
        errors.append(message)


def same(a, b):
    return math.isclose(float(a), float(b), rel_tol=1e-12, abs_tol=1e-15)


root = ET.parse(xml_path).getroot()
proxy = root.find(".//RepresentationProxy[@name='ShadowlessVolumeRepresentation']")
check(proxy is not None, "no RepresentationProxy ShadowlessVolumeRepresentation")
check(proxy.get("base_proxyname") == "UniformGridVolumeRepresentation",
      "the representation is not based on UniformGridVolumeRepresentation")
ext = root.find(".//Extension[@name='UniformGridRepresentation']")
rtype = ext.find("RepresentationType")
check(rtype.get("text") == "Shadowless Volume", f"menu text {rtype.get('text')!r}")
check(ext.find(".//ShareProperties").get("subproxy") == "VolumeRepresentation",
      "does not share the Volume representation's properties")

props = {}
for p in proxy:
    if p.tag.endswith("VectorProperty"):
        props[p.get("name")] = p
settable = {n: p for n, p in props.items() if p.get("information_only") != "1"}
group = [e.get("name") for e in ext.findall(".//PropertyGroup/Property")]
check(sorted(group) == sorted(settable), f"panel group {group} != properties {sorted(settable)}")

mapper = shadowless.vtkAmbientFieldVolumeMapper()  # fresh: its defaults
header = open(rep_header).read()
source = open(rep_header[: -len(".h")] + ".cxx").read()
# Defaults the representation sets differently from the mapper's, on purpose: each must be
# what its constructor sets (this->Mapper->SetX(value);) and what the XML says.
REPRESENTATION_DEFAULTS = {"AsynchronousPrecompute": 1}
for name, value in REPRESENTATION_DEFAULTS.items():
    check(re.search(rf"this->Mapper->Set{name}\({value}\);", source),
          f"{name}: the representation's constructor does not set {value}")

for name, p in props.items():
    doc = p.find("Documentation")
    check(doc is not None and len((doc.text or "").split()) >= 5, f"{name}: no documentation")
    command = p.get("command")
    if p.get("information_only") == "1":
        check(command == "Get" + name and hasattr(mapper, command), f"{name}: command {command}")
        check(re.search(rf"\b{command}\(\);", header), f"{name}: representation lacks {command}()")
        continue
    check(command == "Set" + name, f"{name}: command {command!r}, expected 'Set{name}'")
    check(hasattr(mapper, command), f"{name}: the mapper has no {command}")
    check(re.search(rf"void {command}\((int|double) value\);", header),
          f"{name}: the representation does not forward {command}")
    check(p.get("number_of_elements") == "1", f"{name}: number_of_elements")
    default = float(p.get("default_values"))
    expected = REPRESENTATION_DEFAULTS.get(name, getattr(mapper, "Get" + name)())
    check(same(default, expected), f"{name}: XML default {default} != expected default {expected}")

# Ranges: the XML, the core's table and the mapper's clamps.
specs = {s["name"]: s for s in shadowless.core.parameter_specs()}
for name, s in specs.items():
    p = settable.get(name)
    check(p is not None, f"{name} (parameter_specs) has no XML property")
    if p is None:
        continue
    kind = "IntVectorProperty" if s["integer"] else "DoubleVectorProperty"
    check(p.tag == kind, f"{name}: {p.tag}, expected {kind}")
    dom = p.find("IntRangeDomain" if s["integer"] else "DoubleRangeDomain")
    check(dom is not None, f"{name}: no range domain")
    if dom is None:
        continue
    lo, hi = float(dom.get("min")), float(dom.get("max"))
    check(same(lo, s["min"]) and same(hi, s["max"]), f"{name}: XML [{lo}, {hi}] != core [{s['min']}, {s['max']}]")
    check(same(float(p.get("default_values")), s["default"]),
          f"{name}: XML default {p.get('default_values')} != core {s['default']}")
for name, p in settable.items():
    dom = p.find("IntRangeDomain")
    if dom is None:
        dom = p.find("DoubleRangeDomain")
    if dom is not None:
        getmin, getmax = "Get%sMinValue" % name, "Get%sMaxValue" % name
        check(hasattr(mapper, getmin), f"{name}: has a range in the XML but the mapper no {getmin}")
        if hasattr(mapper, getmin):
            check(same(dom.get("min"), getattr(mapper, getmin)()) and same(dom.get("max"), getattr(mapper, getmax)()),
                  f"{name}: XML [{dom.get('min')}, {dom.get('max')}] != mapper clamps "
                  f"[{getattr(mapper, getmin)()}, {getattr(mapper, getmax)()}]")
        # and the clamp really happens at the XML's limits
        setter = getattr(mapper, "Set" + name)
        big = 10 * float(dom.get("max")) + 10
        setter(int(big) if p.tag == "IntVectorProperty" else big)
        check(same(getattr(mapper, "Get" + name)(), dom.get("max")), f"{name}: not clamped to {dom.get('max')}")
        setter(int(float(p.get("default_values"))) if p.tag == "IntVectorProperty" else float(p.get("default_values")))
    elif p.find("BooleanDomain") is not None:
        check(p.get("default_values") in ("0", "1"), f"{name}: boolean default {p.get('default_values')}")
    else:
        check(p.find("EnumerationDomain") is not None, f"{name}: neither a range, a boolean nor an enumeration")

# Enumerations: the core's tables (shadowless.core.enum_specs(), Enums.h): the XML's
# entries are the table's values in its order, and each is the mapper's constant.
enums = {s["name"]: s["entries"] for s in shadowless.core.enum_specs()}
for name, entries in enums.items():
    p = settable.get(name)
    check(p is not None, f"{name} (enum_specs) has no XML property")
    if p is None:
        continue
    xml_values = [int(e.get("value")) for e in p.findall("EnumerationDomain/Entry")]
    check(xml_values == [e["value"] for e in entries],
          f"{name}: XML values {xml_values} != core table {[e['value'] for e in entries]}")
    check(all(getattr(mapper, e["vtk_name"], None) == e["value"] for e in entries),
          f"{name}: the mapper's constants differ from the core table {entries}")
    check(all((x.get("text") or "").strip() for x in p.findall("EnumerationDomain/Entry")),
          f"{name}: an entry without text")
enum_props = {n for n, p in settable.items() if p.find("EnumerationDomain") is not None}
check(enum_props == set(enums), f"enumerated properties {sorted(enum_props)} != {sorted(enums)}")

# Expert knobs are advanced; the ones a user tunes first are not.
basic = {"QualityPreset", "MaxFieldError", "NumberOfLights", "F0", "FieldResolutionScale", "Dim1", "Dim2",
         "Exposure", "ShadingMode", "KeyLights"}
for name, p in settable.items():
    advanced = p.get("panel_visibility") == "advanced"
    check(advanced == (name not in basic), f"{name}: panel_visibility {p.get('panel_visibility')}")

if errors:
    print("FAILED:\n  " + "\n  ".join(e for e in errors if e))
    sys.exit(1)
print(f"test_plugin_xml: {len(settable)} properties and {len(props) - len(settable)} read-only ones "
      f"agree with the mapper, {len(specs)} core parameter specs and {len(enums)} enum tables")
