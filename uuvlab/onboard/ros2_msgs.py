"""The uuv_msgs types for ROS 2, built from ``uuvlab/onboard/msg`` with rosidl from PyPI.

Why rosidl's generators and a C compiler, not rclpy's dynamic typesupport: the
rclpy of the PyPI wheels (Kilted 9.1.2) has no generic or dynamic publisher
(no ``rclpy`` counterpart of rclcpp's ``GenericPublisher``), and the one RMW the
wheels ship, ``rmw_fastrtps_cpp``, takes only the Fast DDS typesupport, not the
introspection one. So the messages are built as a colcon build of a
``uuv_msgs`` package would build them, by the same generators (the
``ros-kilted-rosidl-*`` wheels): C structs, the Fast DDS (CDR) and
introspection typesupports, the typesupport dispatch and the Python classes,
compiled with the machine's gcc/g++ against the headers and libraries the
wheels install. The type names, fields and RIHS01 type hashes are therefore
exactly the ones a ROS 2 workspace build gives, and any ROS 2 node (``ros2
topic echo``, rosbag2) sees the same types.

The build runs once per (.msg contents, Python, rosidl) into a cache folder
(``$UUVLAB_ROS2_MSGS_DIR``, else ``~/.cache/uuvlab/ros2-msgs``), under a file
lock so that two nodes starting at once build it once; it takes about 30-60 s
on a loaded 2-core machine, later starts take none. Standard library only at
import: rosidl is imported inside ``build``.
"""

from __future__ import annotations

import contextlib
import fcntl
import glob
import hashlib
import io
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
from concurrent.futures import ThreadPoolExecutor
from typing import Any, Dict, List, Sequence, Tuple

from .errors import UuvlabError

PACKAGE = "uuv_msgs"
MSG_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "msg")
MESSAGES: Tuple[str, ...] = ("GroundTruth", "Heading", "HeadingPlan", "ThrusterCommand", "YawControl")
# Bumped when the build itself changes, so an old cache is not reused.
_BUILD_VERSION = "5"
# The typesupports the dispatch library offers: Fast DDS's (what rmw_fastrtps_cpp takes) and
# introspection (what tools that read any type use).
_IMPLEMENTATIONS = ["rosidl_typesupport_fastrtps_c", "rosidl_typesupport_introspection_c"]
# The message packages uuv_msgs depends on (std_msgs/Header, its builtin_interfaces/Time).
_DEPENDS = ("std_msgs", "builtin_interfaces")
#: The RIHS01 type hashes of the .msg files as they are (rosidl's, and rosbags' ``hash_rihs01``
#: gives the same); a change of a .msg file changes its hash, and tests/live/ros2 says so.
RIHS01: Dict[str, str] = {
    "GroundTruth": "RIHS01_0f8523a9331eafc9b212d14987e1d7f33ebe5b9ddfcaca0360fc0aedf55b66fa",
    "Heading": "RIHS01_3636a631654a0e7fb2719a735bfdca721464a98da34ebefb3dbc0289e83b63e3",
    "HeadingPlan": "RIHS01_8de5e07897d4d36e26ebf0211370b2555a51c20a661925b9cd26e3eb5b83f2fd",
    "ThrusterCommand": "RIHS01_79a510c64931448170213123c9a8ceddd1b3c226d25b19e2136b2d6af8face32",
    "YawControl": "RIHS01_83e99fc9b08ceed310bb5d6b8e5fe87ef25ac83f47515a04b32e1ce8416638b0",
}


class MessageBuildError(UuvlabError):
    """The uuv_msgs typesupport could not be generated or compiled (the message says which step)."""


def cache_root() -> str:
    """Where built message packages are kept: ``$UUVLAB_ROS2_MSGS_DIR`` or ``~/.cache/uuvlab/ros2-msgs``."""
    env = os.environ.get("UUVLAB_ROS2_MSGS_DIR")
    if env:
        return env
    return os.path.join(os.path.expanduser("~"), ".cache", "uuvlab", "ros2-msgs")


def build_key(msg_dir: str = MSG_DIR) -> str:
    """A digest of everything the build depends on: the .msg texts, the interpreter, the ROS prefix."""
    h = hashlib.sha256()
    h.update(_BUILD_VERSION.encode())
    h.update(sys.prefix.encode())
    h.update(sysconfig.get_config_var("EXT_SUFFIX").encode())
    for name in MESSAGES:
        with open(os.path.join(msg_dir, name + ".msg"), "rb") as fh:
            h.update(name.encode() + b"\0" + fh.read() + b"\0")
    return h.hexdigest()[:16]


def ensure_built(msg_dir: str = MSG_DIR) -> str:
    """The folder of a built uuv_msgs package for this interpreter, built now if missing.

    The folder holds ``uuv_msgs/`` (the Python package) and ``lib/`` (its
    shared libraries). Use ``activate`` to make it importable.
    """
    root = cache_root()
    out = os.path.join(root, build_key(msg_dir))
    if os.path.isfile(os.path.join(out, "BUILT")):
        return out
    os.makedirs(root, exist_ok=True)
    with open(os.path.join(root, ".lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # another process may be building the same key right now
        if not os.path.isfile(os.path.join(out, "BUILT")):
            work = tempfile.mkdtemp(prefix="build-", dir=root)
            try:
                build(msg_dir, work)
                shutil.rmtree(out, ignore_errors=True)
                os.rename(work, out)
            finally:
                shutil.rmtree(work, ignore_errors=True)
    return out


def activate(built: str) -> None:
    """Make a built uuv_msgs importable in this process (sys.path, and the library path dlopen reads).

    The typesupport dispatch dlopens ``libuuv_msgs__rosidl_typesupport_fastrtps_c.so``
    by bare name when a publisher is made, and the dynamic loader reads
    ``LD_LIBRARY_PATH`` only at process start; so the implementation libraries are
    loaded here by path, and the dispatch's dlopen finds them by their soname. The
    other libraries are found through their rpath.
    """
    import ctypes

    for impl in _IMPLEMENTATIONS:
        ctypes.CDLL(os.path.join(built, "lib", f"lib{PACKAGE}__{impl}.so"), mode=ctypes.RTLD_GLOBAL)
    if built not in sys.path:
        sys.path.insert(0, built)


def message_classes() -> Dict[str, Any]:
    """The uuv_msgs classes ``{"Heading": cls, ...}``, building the package first if needed."""
    activate(ensure_built())
    import importlib

    module = importlib.import_module(PACKAGE + ".msg")
    return {name: getattr(module, name) for name in MESSAGES}


def build(msg_dir: str, out: str) -> None:
    """Generate and compile uuv_msgs into ``out`` (``out/uuv_msgs``, ``out/lib``)."""
    os.environ.setdefault("AMENT_PREFIX_PATH", sys.prefix)  # where ament_index finds the generators' templates
    gen = os.path.join(out, "gen")
    idl_files = _translate(msg_dir, os.path.join(gen, "idl"))
    _generate(idl_files, gen)
    lib = os.path.join(out, "lib")
    os.makedirs(lib)
    _compile_all(gen, lib)
    pkg = os.path.join(out, PACKAGE)
    shutil.copytree(os.path.join(gen, "py", PACKAGE), pkg, ignore=shutil.ignore_patterns("*.c", "*.o"))
    with open(os.path.join(pkg, "__init__.py"), "w", encoding="utf-8") as fh:
        fh.write('"""uuv_msgs, built by uuvlab.onboard.ros2_msgs from uuvlab/onboard/msg."""\n')
    for so in glob.glob(os.path.join(lib, PACKAGE + "_s__*.so")):
        os.rename(so, os.path.join(pkg, os.path.basename(so)))
    shutil.copytree(os.path.join(gen, "c", PACKAGE, "msg"), os.path.join(out, "type_description"), ignore=_not_json)
    shutil.rmtree(gen)
    with open(os.path.join(out, "BUILT"), "w", encoding="utf-8") as fh:
        fh.write(build_key(msg_dir) + "\n")


def _not_json(folder: str, names: List[str]) -> List[str]:
    return [n for n in names if not n.endswith(".json")]


def _translate(msg_dir: str, idl_dir: str) -> List[str]:
    """The .msg files as .idl (rosidl_adapter's own conversion, without its catkin_pkg-reading CLI)."""
    from pathlib import Path

    from rosidl_adapter.msg import convert_msg_to_idl

    src = Path(idl_dir).parent / "src"
    (src / "msg").mkdir(parents=True)
    (Path(idl_dir) / "msg").mkdir(parents=True)
    for name in MESSAGES:
        shutil.copy(os.path.join(msg_dir, name + ".msg"), src / "msg" / (name + ".msg"))
    with contextlib.redirect_stdout(io.StringIO()):  # it prints a line per file
        for name in MESSAGES:
            convert_msg_to_idl(src, PACKAGE, Path("msg") / (name + ".msg"), Path(idl_dir) / "msg")
    return [f"{idl_dir}:msg/{name}.idl" for name in MESSAGES]


def _generate(idl_files: Sequence[str], gen: str) -> None:
    """Run the five rosidl generators, each into ``gen/<kind>/uuv_msgs``."""
    from pathlib import Path

    from ament_index_python import get_package_share_directory
    from rosidl_generator_c.cli import GenerateC
    from rosidl_generator_py.cli import GeneratePython
    from rosidl_typesupport_c.cli import GenerateCTypesupport
    from rosidl_typesupport_fastrtps_c.cli import GenerateFastRTPSCTypesupport
    from rosidl_typesupport_introspection_c.cli import GenerateIntrospectionCTypesupport

    include = sorted({str(Path(get_package_share_directory(p)).parent) for p in _DEPENDS})
    generators: List[Tuple[str, Any]] = [
        ("c", GenerateC("c")),
        ("introspection_c", GenerateIntrospectionCTypesupport("introspection_c")),
        ("fastrtps_c", GenerateFastRTPSCTypesupport("fastrtps_c")),
        ("typesupport_c", GenerateCTypesupport("typesupport_c", typesupport_implementations=_IMPLEMENTATIONS)),
        ("py", GeneratePython("py", typesupport_implementations=["rosidl_typesupport_c"])),
    ]
    for kind, generator in generators:
        target = Path(gen) / kind / PACKAGE
        target.mkdir(parents=True)
        try:
            generator.generate(PACKAGE, list(idl_files), include, target)
        except Exception as err:  # any generator failure is reported as this step's
            raise MessageBuildError(f"rosidl generator {kind} failed: {err}") from err


def _compile_all(gen: str, lib: str) -> None:
    """Compile the generated sources into the libraries a colcon build of uuv_msgs installs.

    Long because it is the link table: each library with its sources and the
    libraries it links, in dependency order, reads best whole.
    """
    prefix = sys.prefix
    pkgs = ["rosidl_runtime_c", "rosidl_typesupport_interface", "rosidl_typesupport_c", "rcutils", "rcpputils"]
    pkgs += ["rosidl_typesupport_fastrtps_c", "rosidl_typesupport_fastrtps_cpp", "rosidl_typesupport_introspection_c"]
    pkgs += ["rosidl_runtime_cpp", "fastcdr", "rmw", "rosidl_dynamic_typesupport", *_DEPENDS]
    inc = [f"-I{prefix}/include/{p}" for p in pkgs] + [f"-I{prefix}/include"]
    inc += [f"-I{os.path.join(gen, k)}" for k in ("c", "introspection_c", "fastrtps_c", "typesupport_c", "py")]
    inc += [f"-I{_numpy_include()}", f"-I{sysconfig.get_paths()['include']}"]
    # $ORIGIN-relative rpaths: the build folder is renamed into the cache once built
    rpath = ["-Wl,-rpath,$ORIGIN", "-Wl,-rpath,$ORIGIN/../lib", f"-Wl,-rpath,{prefix}/lib"]
    link = [f"-L{lib}", f"-L{prefix}/lib", *rpath, "-shared", "-fPIC"]
    p = PACKAGE

    def deps(suffix: str) -> List[str]:
        return [f"-l{d}__{suffix}" for d in _DEPENDS]

    table: List[Tuple[str, str, List[str], List[str]]] = [
        (
            f"lib{p}__rosidl_generator_c.so",
            "c",
            ["c/*/msg/detail/*.c"],
            ["-lrosidl_runtime_c", "-lrcutils", *deps("rosidl_generator_c")],
        ),
        (
            f"lib{p}__rosidl_typesupport_introspection_c.so",
            "c",
            ["introspection_c/*/msg/detail/*.c"],
            [f"-l{p}__rosidl_generator_c", "-lrosidl_runtime_c", *deps("rosidl_typesupport_introspection_c")],
        ),
        (
            f"lib{p}__rosidl_typesupport_fastrtps_c.so",
            "c++",
            ["fastrtps_c/*/msg/detail/*.cpp"],
            [
                f"-l{p}__rosidl_generator_c",
                "-lrosidl_runtime_c",
                "-lrosidl_typesupport_fastrtps_c",
                "-lfastcdr",
                "-lrmw",
            ]
            + deps("rosidl_typesupport_fastrtps_c")
            + deps("rosidl_generator_c"),
        ),
        (
            f"lib{p}__rosidl_typesupport_c.so",
            "c++",
            ["typesupport_c/*/msg/*.cpp"],
            [f"-l{p}__rosidl_generator_c", "-lrosidl_runtime_c", "-lrosidl_typesupport_c", "-lrcpputils", "-lrcutils"],
        ),
        (
            f"lib{p}__rosidl_generator_py.so",
            "c",
            ["py/*/msg/*_s.c"],
            [f"-l{p}__rosidl_generator_c", f"-l{p}__rosidl_typesupport_c", "-lrosidl_runtime_c"]
            + deps("rosidl_generator_py"),
        ),
        (
            f"{p}_s__rosidl_typesupport_c{sysconfig.get_config_var('EXT_SUFFIX')}",
            "c",
            [f"py/*/_{p}_s.ep.rosidl_typesupport_c.c"],
            [
                f"-l{p}__rosidl_generator_py",
                f"-l{p}__rosidl_generator_c",
                f"-l{p}__rosidl_typesupport_c",
                "-lrosidl_runtime_c",
            ],
        ),
    ]
    for target, lang, patterns, libs in table:
        sources = sorted(s for pat in patterns for s in glob.glob(os.path.join(gen, pat)))
        if not sources:
            raise MessageBuildError(f"no generated sources for {target}")
        objects = _compile_objects(lang, sources, inc)
        soname = [f"-Wl,-soname,{target}"]  # dlopen by bare name matches a library already loaded by its soname
        cmd = ["g++" if lang == "c++" else "gcc", *objects, "-o", os.path.join(lib, target), *link, *soname, *libs]
        _run(cmd, target)


def _numpy_include() -> str:
    """numpy's C headers (the generated Python conversions use its array API), found without importing it."""
    import importlib.util

    spec = importlib.util.find_spec("numpy")
    if spec is None or not spec.submodule_search_locations:
        raise MessageBuildError("numpy is not installed (rclpy needs it)")
    root = list(spec.submodule_search_locations)[0]
    for sub in ("_core", "core"):  # numpy 2, numpy 1
        include = os.path.join(root, sub, "include")
        if os.path.isdir(include):
            return include
    raise MessageBuildError(f"numpy's C headers are not under {root}")


def _compile_objects(lang: str, sources: Sequence[str], inc: Sequence[str]) -> List[str]:
    """Object files of ``sources``, two compilers at a time (the machines have two cores)."""
    compiler = ["g++", "-std=c++17"] if lang == "c++" else ["gcc", "-std=c11"]

    def one(src: str) -> str:
        obj = src + ".o"
        _run([*compiler, "-O1", "-fPIC", "-w", *inc, "-c", src, "-o", obj], os.path.basename(src))
        return obj

    with ThreadPoolExecutor(max_workers=2) as pool:
        return list(pool.map(one, sources))


def _run(cmd: Sequence[str], what: str) -> None:
    try:
        done = subprocess.run(list(cmd), capture_output=True, text=True, check=False)
    except OSError as err:  # no compiler on this machine
        raise MessageBuildError(f"compiling {what} failed: cannot run {cmd[0]} ({err.strerror or err})") from err
    if done.returncode != 0:
        tail = (done.stderr or done.stdout).strip().splitlines()[-5:]
        raise MessageBuildError(f"compiling {what} failed: " + " | ".join(tail))


def type_hashes(built: str = "") -> Dict[str, str]:
    """The RIHS01 type hash of each uuv_msgs type, as rosidl computed it at build time.

    rosidl_generator_type_description writes each type's description and hash
    (``msg/<Name>.json``) and the C typesupport embeds the same hash, which is
    what rclpy announces on the graph and rosbag2 records.
    """
    import json

    folder = os.path.join(built or ensure_built(), "type_description")
    out: Dict[str, str] = {}
    for name in MESSAGES:
        with open(os.path.join(folder, name + ".json"), encoding="utf-8") as fh:
            doc = json.load(fh)
        (entry,) = [h for h in doc["type_hashes"] if h["type_name"] == f"{PACKAGE}/msg/{name}"]
        out[name] = entry["hash_string"]
    return out


if __name__ == "__main__":  # python -m uuvlab.onboard.ros2_msgs: build now and print the hashes
    for _name, _hash in sorted(type_hashes().items()):
        print(f"{PACKAGE}/msg/{_name} {_hash}")
