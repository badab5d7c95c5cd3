# SPDX-License-Identifier: MIT
"""Reads Doxygen's XML of the public headers (`cmake --build build --target
doc` writes build/doc/xml): the options structs, their fields'
descriptions, and which field each metafile key of a struct's Visit reads.
Used by scripts/check_api_docs and scripts/make_config_doc."""
import glob, os, re, xml.etree.ElementTree as ET

def text_of(e):
    return re.sub(r"\s+", " ", "".join(e.itertext())).strip() if e is not None else ""

class ApiDocs:
    """Options structs from Doxygen's XML: fields, their descriptions, and
    which metafile key each Visit call maps to which field."""
    def __init__(self, xml_dir, include_dir):
        self.include_dir = include_dir
        self.compounds = {}
        for path in glob.glob(os.path.join(xml_dir, "*.xml")):
            root = ET.parse(path).getroot()
            c = root.find("compounddef")
            if c is None or c.get("kind") not in ("struct", "class"):
                continue
            name = text_of(c.find("compoundname"))
            fields, visit = {}, None
            for m in c.iter("memberdef"):
                mname = text_of(m.find("name"))
                if m.get("kind") == "variable":
                    desc = text_of(m.find("briefdescription")) or text_of(m.find("detaileddescription"))
                    loc = m.find("location")
                    fields[mname] = (text_of(m.find("type")), desc,
                                     (loc.get("file"), int(loc.get("line"))))
                elif m.get("kind") == "function" and mname == "Visit":
                    loc = m.find("location")
                    if loc is not None and loc.get("bodystart"):
                        visit = (loc.get("bodyfile"), int(loc.get("bodystart")), int(loc.get("bodyend")))
            bases = [text_of(b) for b in c.findall("basecompoundref")]
            self.compounds[name] = {"fields": fields, "visit": visit, "bases": bases}

    def find(self, type_name, scope):
        """The compound a type names, looked up as C++ would from `scope`."""
        type_name = re.sub(r"^(const\s+)?", "", type_name).strip()
        parts = scope.split("::")
        for i in range(len(parts), -1, -1):
            candidate = "::".join(parts[:i] + [type_name])
            if candidate in self.compounds:
                return candidate
        return None

    VISIT_CALL = re.compile(
        r'v\.\w+\(\s*"([^"]+)"\s*,\s*&([\w.]+)|(\w+(?:::\w+)*)(\.|::)Visit\(\s*v\s*\)')

    def key_fields(self, compound):
        """{metafile key: (type, description, (file, line))} of the fields a
        struct's Visit reads, through base classes (Base::Visit(v)) and
        composed groups (member.Visit(v))."""
        info = self.compounds.get(compound)
        out = {}
        if not info or not info["visit"]:
            return out
        f, start, end = info["visit"]
        if not os.path.isabs(f):
            f = os.path.join(self.include_dir, f)
        with open(f) as source:
            body = "".join(source.readlines()[start - 1:end])
        for m in self.VISIT_CALL.finditer(body):
            if m.group(1):
                out[m.group(1)] = self.resolve(compound, m.group(2))
            else:
                target, sep = m.group(3), m.group(4)
                sub = self.find(target, compound) if sep == "::" else self.field_type(compound, target)
                if sub:
                    out.update(self.key_fields(sub))
        return out

    def keys(self, compound):
        """{metafile key: description} of a struct's Visit."""
        return {key: field[1] if field else ""
                for key, field in self.key_fields(compound).items()}

    def field(self, compound, name):
        seen = [compound]
        while seen:
            c = seen.pop(0)
            info = self.compounds.get(c)
            if not info:
                continue
            if name in info["fields"]:
                return c, info["fields"][name]
            seen += [self.find(b, c) or b for b in info["bases"]]
        return None, None

    def field_type(self, compound, name):
        c, f = self.field(compound, name)
        return self.find(f[0], c) if f else None

    def resolve(self, compound, expr):
        """The field `expr` ("occlusion.measured_occlusion_radius") names."""
        parts = expr.split(".")
        c = compound
        for p in parts[:-1]:
            c = self.field_type(c, p)
            if not c:
                return None
        return self.field(c, parts[-1])[1]
