"""Build ``JKRImpact.fmu`` (FMI 2.0 Co-Simulation) from the C sources with the machine's compiler.

The FMI headers come from the installed fmpy package (nothing is vendored). The shared library
links only libm, exports only the FMI functions (``-fvisibility=hidden``; the headers mark the FMI
functions visible) and builds warning-free under strict flags (``-Werror``). The FMU carries its
sources, the generated value-reference header included, so it can be rebuilt on other platforms.
"""

from __future__ import annotations

import hashlib
import os
import platform
import shutil
import subprocess
import tempfile
import uuid
import zipfile
from importlib import resources
from pathlib import Path
from xml.sax.saxutils import quoteattr

from .variables import DEFAULT_EXPERIMENT, UNITS, VARIABLES, c_header

MODEL_IDENTIFIER = "JKRImpact"
SOURCES = ("jkr_model.c", "jkr_access.c", "fmu_instance.c", "fmi2_cs.c")
HEADERS = ("jkr_model.h", "jkr_access.h", "fmu_instance.h")
CFLAGS = ("-std=c99", "-O2", "-Wall", "-Wextra", "-Wpedantic", "-Wshadow", "-Wconversion", "-Werror", "-fPIC",
          "-fvisibility=hidden")
LOG_CATEGORIES = (("logEvents", "contacts and separations"), ("logStatusError", "errors, with their reason"),
                  ("logAll", "everything"))


class BuildError(RuntimeError):
    """The C compiler failed or is missing; the message holds its output."""


def fmi_headers() -> Path:
    """The FMI headers shipped with the installed fmpy."""
    import fmpy

    path = Path(fmpy.__file__).parent / "c-code"
    if not (path / "fmi2Functions.h").exists():
        raise BuildError(f"fmpy at {path.parent} ships no FMI headers (c-code/fmi2Functions.h)")
    return path


def source_dir() -> Path:
    return Path(str(resources.files("fmu").joinpath("src")))


def platform_folder() -> str:
    system = {"Linux": "linux", "Darwin": "darwin", "Windows": "win"}[platform.system()]
    return system + ("64" if platform.architecture()[0] == "64bit" else "32")


def model_guid() -> str:
    """A GUID derived from the sources and the variable table: same code, same GUID."""
    digest = hashlib.sha256()
    for name in SOURCES + HEADERS:
        digest.update((source_dir() / name).read_bytes())
    digest.update(repr(VARIABLES).encode())
    return "{" + str(uuid.UUID(bytes=digest.digest()[:16], version=5)) + "}"


def model_description(guid: str) -> str:
    """modelDescription.xml for FMI 2.0 Co-Simulation."""
    index = {v.name: i for i, v in enumerate(VARIABLES, start=1)}
    def unit(name: str, base: dict[str, int]) -> str:
        exponents = " ".join(f'{k}="{e}"' for k, e in base.items())
        return f"    <Unit name={quoteattr(name)}><BaseUnit {exponents}/></Unit>"

    units = "\n".join(unit(name, base) for name, base in UNITS.items())
    variables = []
    for v in VARIABLES:
        variability = "fixed" if v.causality == "parameter" else ("continuous" if v.type == "Real" else "discrete")
        initial = ' initial="calculated"' if v.causality == "output" else ""
        start = ""
        if v.start is not None:
            start = f' start="{str(v.start).lower() if v.type == "Boolean" else repr(v.start)}"'
        unit = f' unit="{v.unit}"' if v.unit and v.type == "Real" else ""
        variables.append(f'    <ScalarVariable name="{v.name}" valueReference="{v.vr}" causality="{v.causality}" '
                         f'variability="{variability}"{initial} description={quoteattr(v.description)}>\n'
                         f'      <{v.type}{start}{unit}/>\n    </ScalarVariable>')
    outputs = "\n".join(f'      <Unknown index="{index[v.name]}"/>' for v in VARIABLES if v.causality == "output")
    experiment = " ".join(f'{k}="{v!r}"' for k, v in DEFAULT_EXPERIMENT.items())
    files = "\n".join(f'      <File name="{name}"/>' for name in SOURCES)
    categories = "\n".join(f'    <Category name="{n}" description={quoteattr(d)}/>' for n, d in LOG_CATEGORIES)
    return f'''<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="{MODEL_IDENTIFIER}" guid="{guid}"
  description="Head-on impact of two adhesive elastic spheres (or a sphere and a wall) on the hysteretic JKR branch"
  generationTool="jkr-impact" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="{MODEL_IDENTIFIER}" canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false"
    canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="false"
    canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false">
    <SourceFiles>
{files}
    </SourceFiles>
  </CoSimulation>
  <UnitDefinitions>
{units}
  </UnitDefinitions>
  <LogCategories>
{categories}
  </LogCategories>
  <DefaultExperiment {experiment}/>
  <ModelVariables>
{chr(10).join(variables)}
  </ModelVariables>
  <ModelStructure>
    <Outputs>
{outputs}
    </Outputs>
    <InitialUnknowns>
{outputs}
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
'''


def compile_library(build: Path, guid: str, cc: str | None = None) -> Path:
    """Compile the shared library into ``build``; raise BuildError with the compiler's output."""
    compiler = cc or os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if not compiler:
        raise BuildError("no C compiler found (set CC or install cc/gcc)")
    library = build / f"{MODEL_IDENTIFIER}{'.dylib' if platform.system() == 'Darwin' else '.so'}"
    command = [compiler, *CFLAGS, "-shared", f"-I{fmi_headers()}", f"-I{build}", f"-I{source_dir()}",
               f'-DMODEL_GUID="{guid}"', *(str(source_dir() / s) for s in SOURCES), "-o", str(library), "-lm"]
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        raise BuildError(f"compiling the FMU failed:\n{' '.join(command)}\n{done.stderr}")
    return library


def build_fmu(path: str | Path = f"{MODEL_IDENTIFIER}.fmu", cc: str | None = None) -> Path:
    """Build the FMI 2.0 Co-Simulation FMU at ``path``; returns the path. Nothing is left half-written:
    the archive is assembled in a temporary folder and moved into place at the end."""
    path = Path(path)
    guid = model_guid()
    with tempfile.TemporaryDirectory() as tmp:
        build = Path(tmp)
        (build / "jkr_variables.h").write_text(c_header())
        library = compile_library(build, guid, cc)
        archive = build / "out.fmu"
        with zipfile.ZipFile(archive, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("modelDescription.xml", model_description(guid))
            z.write(library, f"binaries/{platform_folder()}/{library.name}")
            for name in SOURCES + HEADERS:
                z.write(source_dir() / name, f"sources/{name}")
            z.write(build / "jkr_variables.h", "sources/jkr_variables.h")
        path.parent.mkdir(parents=True, exist_ok=True)
        shutil.move(str(archive), path)
    return path
