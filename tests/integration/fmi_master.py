"""A small FMI 2.0 co-simulation master of the tests' own, written from the standard's text with
Python's zipfile, ElementTree and ctypes: it shares no code with the rig's importer (fmi/), so
that what it finds of the rig's exported FMUs is found by another reading of the standard."""
import ctypes
import os
import tempfile
import xml.etree.ElementTree as ET
import zipfile

OK, WARNING, DISCARD, ERROR, FATAL = 0, 1, 2, 3, 4
CO_SIMULATION = 1

LOGGER = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p,
                          ctypes.c_char_p)  # the format string; the variadic rest is not read
ALLOCATE = ctypes.CFUNCTYPE(ctypes.c_void_p, ctypes.c_size_t, ctypes.c_size_t)
FREE = ctypes.CFUNCTYPE(None, ctypes.c_void_p)
STEP_FINISHED = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_int)


class Callbacks(ctypes.Structure):
    _fields_ = [("logger", LOGGER), ("allocateMemory", ALLOCATE), ("freeMemory", FREE),
                ("stepFinished", STEP_FINISHED), ("componentEnvironment", ctypes.c_void_p)]


class Description:
    """modelDescription.xml: the variables by name, the units, the model structure."""

    def __init__(self, xml_text):
        self.root = ET.fromstring(xml_text)
        self.guid = self.root.get("guid")
        self.identifier = self.root.find("CoSimulation").get("modelIdentifier")
        ex = self.root.find("DefaultExperiment")
        self.step_size = float(ex.get("stepSize")) if ex is not None and ex.get("stepSize") else None
        self.variables = []
        for sv in self.root.find("ModelVariables"):
            types = [c for c in sv if c.tag in ("Real", "Integer", "Boolean", "String", "Enumeration")]
            self.variables.append({"name": sv.get("name"), "vr": int(sv.get("valueReference")),
                                   "causality": sv.get("causality", "local"),
                                   "variability": sv.get("variability", "continuous"),
                                   "initial": sv.get("initial"), "types": types,
                                   "type": types[0].tag if types else None,
                                   "unit": types[0].get("unit") if types else None,
                                   "start": types[0].get("start") if types else None})
        self.by_name = {v["name"]: v for v in self.variables}
        self.units = {}
        ud = self.root.find("UnitDefinitions")
        for u in (ud if ud is not None else []):
            base = u.find("BaseUnit")
            self.units[u.get("name")] = dict(base.attrib) if base is not None else {}
        ms = self.root.find("ModelStructure")
        self.outputs = [dict(u.attrib) for u in ms.find("Outputs")] if ms.find("Outputs") is not None else []

    def problems(self):
        """What the FMI 2.0 standard's rules say is wrong with the description (its element
        order, the causality/variability/initial combinations of its table, units that are
        not defined, model structure indices), as a list of sentences."""
        out = []
        order = ["ModelExchange", "CoSimulation", "UnitDefinitions", "TypeDefinitions",
                 "LogCategories", "DefaultExperiment", "VendorAnnotations", "ModelVariables",
                 "ModelStructure"]
        seen = [c.tag for c in self.root]
        if [t for t in order if t in seen] != seen:
            out.append(f"elements out of the standard's order: {seen}")
        for req in ("fmiVersion", "modelName", "guid"):
            if not self.root.get(req):
                out.append(f"fmiModelDescription has no {req}")
        vrs = {}
        for v in self.variables:
            n = v["name"]
            if len(v["types"]) != 1:
                out.append(f"{n}: {len(v['types'])} type elements, not one")
                continue
            key = (v["type"], v["vr"])
            if key in vrs:
                out.append(f"{n}: valueReference {v['vr']} of {v['type']} also {vrs[key]}'s")
            vrs[key] = n
            c, var, ini = v["causality"], v["variability"], v["initial"]
            # The standard's table of combinations (FMI 2.0, section 2.2.7).
            allowed = {
                "parameter": ({"fixed", "tunable"}, {None, "exact"}),
                "calculatedParameter": ({"fixed", "tunable"}, {None, "calculated", "approx"}),
                "input": ({"discrete", "continuous"}, {None}),
                "output": ({"constant", "discrete", "continuous"}, {None, "exact", "calculated", "approx"}),
                "local": ({"constant", "fixed", "tunable", "discrete", "continuous"},
                          {None, "exact", "calculated", "approx"}),
                "independent": ({"continuous"}, {None}),
            }
            if c not in allowed:
                out.append(f"{n}: unknown causality {c}")
                continue
            if var not in allowed[c][0]:
                out.append(f"{n}: causality {c} with variability {var}")
            if ini not in allowed[c][1]:
                out.append(f"{n}: causality {c} with initial {ini}")
            needs_start = c in ("parameter", "input") or ini in ("exact", "approx")
            if needs_start and v["start"] is None:
                out.append(f"{n}: needs a start value")
            if ini == "calculated" and v["start"] is not None:
                out.append(f"{n}: initial calculated with a start value")
            if v["type"] != "Real" and v["unit"] is not None:
                out.append(f"{n}: a unit on a {v['type']}")
            if v["unit"] is not None and v["unit"] not in self.units:
                out.append(f"{n}: unit {v['unit']} not in UnitDefinitions")
        for o in self.outputs:
            i = int(o["index"])
            if not 1 <= i <= len(self.variables) or self.variables[i - 1]["causality"] != "output":
                out.append(f"ModelStructure Outputs index {i} is not an output")
            for d in (o.get("dependencies") or "").split():
                if not 1 <= int(d) <= len(self.variables):
                    out.append(f"output {i}: dependency {d} out of range")
        listed = {int(o["index"]) for o in self.outputs}
        for k, v in enumerate(self.variables, 1):
            if v["causality"] == "output" and k not in listed:
                out.append(f"{v['name']}: an output not in ModelStructure Outputs")
        return out


class Fmu:
    """An unpacked FMU and its binary; instantiate() gives an Instance."""

    def __init__(self, path):
        self.tmp = tempfile.TemporaryDirectory(prefix="fmi_master_")
        with zipfile.ZipFile(path) as z:
            z.extractall(self.tmp.name)
        with open(os.path.join(self.tmp.name, "modelDescription.xml"), "rb") as f:
            self.md = Description(f.read())
        so = os.path.join(self.tmp.name, "binaries", "linux64", self.md.identifier + ".so")
        self.lib = ctypes.CDLL(so)
        L = self.lib
        c, vr, sz = ctypes.c_void_p, ctypes.POINTER(ctypes.c_uint), ctypes.c_size_t
        L.fmi2Instantiate.restype = c
        L.fmi2Instantiate.argtypes = [ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p,
                                      ctypes.POINTER(Callbacks), ctypes.c_int, ctypes.c_int]
        L.fmi2SetupExperiment.argtypes = [c, ctypes.c_int, ctypes.c_double, ctypes.c_double,
                                          ctypes.c_int, ctypes.c_double]
        for name in ("fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2Terminate",
                     "fmi2Reset"):
            getattr(L, name).argtypes = [c]
        L.fmi2FreeInstance.argtypes = [c]
        L.fmi2FreeInstance.restype = None
        L.fmi2GetReal.argtypes = [c, vr, sz, ctypes.POINTER(ctypes.c_double)]
        L.fmi2SetReal.argtypes = [c, vr, sz, ctypes.POINTER(ctypes.c_double)]
        L.fmi2SetInteger.argtypes = [c, vr, sz, ctypes.POINTER(ctypes.c_int)]
        L.fmi2SetBoolean.argtypes = [c, vr, sz, ctypes.POINTER(ctypes.c_int)]
        L.fmi2DoStep.argtypes = [c, ctypes.c_double, ctypes.c_double, ctypes.c_int]
        for name in ("fmi2SetupExperiment", "fmi2EnterInitializationMode", "fmi2ExitInitializationMode",
                     "fmi2Terminate", "fmi2Reset", "fmi2GetReal", "fmi2SetReal", "fmi2SetInteger",
                     "fmi2SetBoolean", "fmi2DoStep"):
            getattr(L, name).restype = ctypes.c_int

    def instantiate(self):
        return Instance(self)

    def close(self):
        self.tmp.cleanup()


class Instance:
    def __init__(self, fmu):
        self.fmu, self.L, self.messages = fmu, fmu.lib, []
        libc = ctypes.CDLL(None)
        libc.calloc.restype = ctypes.c_void_p
        libc.calloc.argtypes = [ctypes.c_size_t, ctypes.c_size_t]
        libc.free.argtypes = [ctypes.c_void_p]
        self._cb = Callbacks(LOGGER(self._log), ALLOCATE(lambda n, s: libc.calloc(n, s)),
                             FREE(lambda p: libc.free(p)), STEP_FINISHED(0), None)
        uri = "file://" + os.path.join(fmu.tmp.name, "resources")
        self.c = self.L.fmi2Instantiate(b"master", CO_SIMULATION, fmu.md.guid.encode(), uri.encode(),
                                        ctypes.byref(self._cb), 0, 0)
        if not self.c:
            raise RuntimeError(f"fmi2Instantiate refused: {self.messages}")

    def _log(self, env, name, status, category, fmt):
        self.messages.append((status, (category or b"").decode()))

    def vrs(self, names):
        return (ctypes.c_uint * len(names))(*[self.fmu.md.by_name[n]["vr"] for n in names])

    def get(self, names):
        out = (ctypes.c_double * len(names))()
        st = self.L.fmi2GetReal(self.c, self.vrs(names), len(names), out)
        return st, list(out)

    def set(self, values):
        """values: {name: number}, each set with its variable's type."""
        st = OK
        for n, x in values.items():
            t = self.fmu.md.by_name[n]["type"]
            vr = self.vrs([n])
            if t == "Real":
                st = max(st, self.L.fmi2SetReal(self.c, vr, 1, (ctypes.c_double * 1)(x)))
            elif t == "Integer":
                st = max(st, self.L.fmi2SetInteger(self.c, vr, 1, (ctypes.c_int * 1)(int(x))))
            else:
                st = max(st, self.L.fmi2SetBoolean(self.c, vr, 1, (ctypes.c_int * 1)(1 if x else 0)))
        return st

    def setup(self, start=0.0):
        return self.L.fmi2SetupExperiment(self.c, 0, 0.0, start, 0, 0.0)

    def enter_init(self):
        return self.L.fmi2EnterInitializationMode(self.c)

    def exit_init(self):
        return self.L.fmi2ExitInitializationMode(self.c)

    def step(self, t, h):
        return self.L.fmi2DoStep(self.c, t, h, 1)

    def terminate(self):
        return self.L.fmi2Terminate(self.c)

    def free(self):
        self.L.fmi2FreeInstance(self.c)
        self.c = None
