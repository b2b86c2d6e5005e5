"""Turning a connection's bytes into message objects (rosbags typestores).

Definitions embedded in the file come first (ROS 1 connection headers, MCAP
schemas, rosbag2 ``message_definitions``); types the file does not define
come from the stock ROS 1 Noetic / ROS 2 Humble stores plus uuv_msgs, plus
any ``.msg`` folders the caller gives (``msg_dirs``, laid out
``<pkg>/msg/<Name>.msg`` or ``<dir>/<Name>.msg`` with the package the dir's
parent's name).
"""

from __future__ import annotations

import weakref
from collections.abc import Callable, Sequence
from pathlib import Path
from types import SimpleNamespace
from typing import Any, cast

from rosbags.interfaces import Nodetype
from rosbags.interfaces.typing import Typesdict
from rosbags.typesys import Stores, get_types_from_idl, get_types_from_msg, get_typestore
from rosbags.typesys.base import TypesysError, normalize_fieldname
from rosbags.typesys.store import Typestore

from ..errors import PathLike
from ..readers.base import Connection
from ..types import typestore, uuv_types

Deserializer = Callable[[bytes], object]

#: deserializer -> (its typestore, message type, "ros1" or "cdr"): what batch decoding (``vector``) needs
_VECTOR: weakref.WeakKeyDictionary[Deserializer, tuple[Typestore, str, str]] = weakref.WeakKeyDictionary()


def vector_of(des: Deserializer) -> tuple[Typestore, str, str] | None:
    """The typestore, type and serialization behind a deserializer ``Decoders.make`` made (else None)."""
    return _VECTOR.get(des)


def _msg_dir_types(msg_dirs: Sequence[PathLike]) -> Typesdict:
    """Types of every ``.msg`` file under the given folders."""
    out: Typesdict = {}
    for d in msg_dirs:
        for f in sorted(Path(d).rglob("*.msg")):
            pkg = f.parent.parent.name if f.parent.name == "msg" else f.parent.name
            out.update(get_types_from_msg(f.read_text(encoding="utf-8"), f"{pkg}/msg/{f.stem}"))
    return out


def _embedded(conn: Connection) -> Typesdict:
    """The types a connection's embedded definition declares (may raise TypesysError)."""
    if conn.msgdef_format == "msg":
        return dict(get_types_from_msg(conn.msgdef, conn.msgtype))
    sep = "=" * 80 + "\n"
    typs: Typesdict = {}
    if conn.msgdef.startswith(f"{sep}IDL: "):
        for part in conn.msgdef.split(sep)[1:]:
            _, idl = part.split("\n", 1)
            typs.update(get_types_from_idl(idl))
    else:
        typs.update(get_types_from_idl(conn.msgdef))
    return typs


class Decoders:
    """Deserializers per connection, built on first use; failures are kept as reasons."""

    def __init__(self, msg_dirs: Sequence[PathLike] = ()) -> None:
        self._extra = _msg_dir_types(msg_dirs) if msg_dirs else {}
        self._bases: dict[str, Typestore] = {}
        self._embedded: dict[str, Typestore] = {}
        # (serialization, type, definition format, text) -> the store it went into: the four probes'
        # connections, say, carry one definition; parsing and registering it again changes nothing
        self._defined: dict[tuple[str, str, str, str], Typestore] = {}

    def _base(self, flavour: str) -> Typestore:
        """Stock store + uuv_msgs (+ msg_dirs) for connections that carry no definition."""
        if flavour not in self._bases:
            if not self._extra:
                self._bases[flavour] = typestore("ros1" if flavour == "ros1" else "ros2")
            else:
                store = get_typestore(Stores.ROS1_NOETIC if flavour == "ros1" else Stores.ROS2_HUMBLE)
                store.register(uuv_types())
                store.register(self._extra)
                self._bases[flavour] = store
        return self._bases[flavour]

    def _store_for(self, conn: Connection, flavour: str) -> Typestore:
        if not conn.msgdef_format or not conn.msgdef.strip():
            return self._base(flavour)
        key = (flavour, conn.msgtype, conn.msgdef_format, conn.msgdef)
        known = self._defined.get(key)
        if known is not None:
            return known
        store = self._defined[key] = self._register(conn, flavour)
        return store

    def _register(self, conn: Connection, flavour: str) -> Typestore:
        """The store holding ``conn``'s embedded definition, registered now (may raise TypesysError)."""
        typs = _embedded(conn)
        store = self._embedded.get(flavour)
        if store is None:
            store = self._embedded[flavour] = get_typestore(Stores.EMPTY)
        try:
            store.register(typs)
        except TypesysError:
            # two connections define one type differently: give this one its own store
            store = get_typestore(Stores.EMPTY)
            store.register(typs)
        return store

    def make(self, conn: Connection) -> tuple[Deserializer | None, str]:
        """A deserializer for ``conn``, or (None, the reason it cannot be decoded)."""
        if conn.serialization not in ("cdr", "ros1"):
            return None, f"serialization {conn.serialization!r} is not cdr or ros1"
        if not conn.msgtype:
            return None, "the channel has no message type (schemaless)"
        flavour = conn.serialization
        try:
            store = self._store_for(conn, flavour)
            if conn.msgtype not in store.fielddefs:
                return None, f"no definition of message type {conn.msgtype!r} in the file, the stock types or msg_dirs"
            view = _FieldsOnly(store)
            view.resolve(conn.msgtype)  # every nested type defined, now, not mid-loop
        except Exception as err:  # noqa: BLE001 - a damaged definition can make rosbags' parser raise anything
            return None, f"definition of {conn.msgtype!r} unusable: {type(err).__name__}: {err}"
        des = _lean(store, conn.msgtype, flavour)
        # the layout walk reads field definitions only, so a connection decoded by layout never
        # has rosbags generate its deserializer code (~1.5 ms a type, most of a bag's set-up)
        _VECTOR[des] = (cast(Typestore, view), conn.msgtype, flavour)
        return des, ""


class _FieldsOnly:
    """A typestore seen through its field definitions: ``get_msgdef(name).fields`` and
    ``max_sequence_length``, all that ``vector``'s layout walk and rosbags' alignment helpers
    (``serde.utils.align``, ``align_after``) read of the store they are given."""

    def __init__(self, store: Typestore) -> None:
        self.fielddefs = store.fielddefs
        self.max_sequence_length = store.max_sequence_length
        self._memo: dict[str, SimpleNamespace] = {}

    def get_msgdef(self, name: str) -> SimpleNamespace:
        """The fields of ``name`` as ``Typestore.get_msgdef(name).fields`` lists them (KeyError if undefined)."""
        got = self._memo.get(name)
        if got is None:
            fields = [(normalize_fieldname(n), desc) for n, desc in self.fielddefs[name][1]]
            got = self._memo[name] = SimpleNamespace(fields=fields)
        return got

    def resolve(self, name: str) -> None:
        """Raise KeyError naming the first type ``name`` needs that is not defined."""
        todo, seen = [name], set()
        while todo:
            typ = todo.pop()
            if typ in seen:
                continue
            seen.add(typ)
            for _field, desc in self.get_msgdef(typ).fields:
                while desc[0] in (Nodetype.ARRAY, Nodetype.SEQUENCE):
                    desc = desc[1][0]
                if desc[0] == Nodetype.NAME:
                    todo.append(desc[1])


def _lean(store: Typestore, name: str, flavour: str) -> Deserializer:
    """The typestore's generated deserializer for one type, generated on its first message and bound then.

    Does what ``Typestore.deserialize_cdr`` / ``deserialize_ros1`` do (the
    same generated functions, the same size checks) without looking the type
    up again for every message, and without copying the payload.
    """
    # Generated on the first message (a connection decoded by layout never needs them).
    cls: Any = None
    ros1_fn: Any = None
    le: Any = None
    be: Any = None

    def generate() -> None:
        nonlocal cls, ros1_fn, le, be
        try:
            md = store.get_msgdef(name)
        except Exception as err:  # noqa: BLE001 - a damaged definition can make rosbags' code generator raise anything
            # every message of the connection fails alike: say why, and do not generate again per message
            ros1_fn = le = be = _refuse(f"definition of {name!r} unusable: {type(err).__name__}: {err}")
            return
        cls, ros1_fn, le, be = md.cls, md.deserialize_ros1, md.deserialize_cdr_le, md.deserialize_cdr_be

    if flavour == "ros1":

        def ros1(data: bytes) -> object:
            if ros1_fn is None:
                generate()
            msg, pos = ros1_fn(data, 0, cls, store)
            if pos != len(data):
                raise ValueError(f"ROS1 message size mismatch for {name!r}")
            return msg

        return ros1

    def cdr(data: bytes) -> object:
        if len(data) < 4 or data[0] != 0 or data[1] > 1:
            raise ValueError("invalid or unsupported CDR encapsulation")
        if le is None:
            generate()
        msg, pos = (le if data[1] else be)(memoryview(data)[4:], 0, cls, store)
        if pos + 4 + 3 < len(data):
            raise ValueError(f"CDR message size mismatch for {name!r}")
        return msg

    return cdr


def _refuse(reason: str) -> Callable[..., Any]:
    def refuse(*_args: Any) -> Any:
        raise ValueError(reason)

    return refuse
