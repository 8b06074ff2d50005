"""Reading the YAML files of studies and fits: one reader, one set of messages (docs/file-formats.md).

Every problem is a :class:`~vm_studio.model.errors.VMFileError` naming the file, the line, the field and
what was expected, as for the databases: :func:`read_file_bytes` (missing, a folder or device, too
large), :func:`decode` (not UTF-8), :func:`parse_yaml` (safe loader of the databases: no anchors,
tags or Python objects; line numbers kept), :func:`document` (empty, not a mapping, another
``format`` or ``version``, unknown top-level keys) and :class:`Reader` for typed fields.
"""

from __future__ import annotations

import contextlib
import hashlib
import math
import stat
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import yaml

from vm_studio.model import schema, storage
from vm_studio.model.errors import VMFileError
from vm_studio.model.schema import kind_of  # re-exported: one wording for values in messages

__all__ = ["Reader", "decode", "document", "kind_of", "parse_yaml", "read_file_bytes", "read_text"]


def _has(container: Any, key: Any) -> bool:
    if isinstance(container, list):
        return isinstance(key, int) and 0 <= key < len(container)
    return key in container


class Reader:
    """Typed access to the parsed study with errors naming file, line, field and expectation."""

    def __init__(self, path: Path | None) -> None:
        self.path = path

    def error(self, message: str, container: Any, key: Any, where: str, expected: str) -> VMFileError:
        # a parsed mapping or list has lines and line; one built here (e.g. [name] for a single muscle
        # name) or any other value has neither
        lines = getattr(container, "lines", None)
        known = lines is not None and _has(lines, key)
        line = lines[key] if known else getattr(container, "line", None)
        return VMFileError(message, self.path, line, where or None, expected)

    def mapping(self, container: Any, key: Any, where: str, value: Any = ...) -> Mapping:
        value = container[key] if value is ... else value
        if not isinstance(value, Mapping):
            raise self.error(
                f"{where} must be a mapping, got {kind_of(value)}", container, key, where, "a mapping"
            )
        return value

    def keys(self, d: Mapping, allowed, where: str) -> None:
        for k in d:
            if k not in allowed:
                at = f"{where}.{k}" if where else str(k)
                raise self.error(
                    f"unknown key {schema.excerpt(k)}" + (f" in {where}" if where else ""),
                    d,
                    k,
                    at,
                    "one of " + ", ".join(allowed),
                )

    def require(self, d: Mapping, key: str, where: str, expected: str) -> Any:
        if key not in d:
            at = f"{where}.{key}" if where else key
            raise self.error(f"missing key {key!r}", d, None, at, expected)
        return d[key]

    def number(
        self, d: Mapping, key: Any, where: str, default: Any = ..., low=None, high=None, integer=False
    ) -> Any:
        if not _has(d, key):
            if default is ...:
                raise self.error(f"missing key {key!r}", d, None, where, "a number")
            return default
        value = d[key]
        expected = "a whole number" if integer else "a number"
        if low is not None or high is not None:
            expected += f" in [{low if low is not None else '-inf'}, {high if high is not None else 'inf'}]"
        if isinstance(value, str):  # YAML 1.1 reads "5e-3" (no dot) as text
            with contextlib.suppress(ValueError):
                value = float(value.strip())
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.error(f"{where} must be a number, got {kind_of(value)}", d, key, where, expected)
        try:
            number = float(value)
        except OverflowError:
            number = math.inf
        if not math.isfinite(number):
            raise self.error(
                f"{where} must be a finite number, got {kind_of(value)}", d, key, where, expected
            )
        if integer and number != int(number):
            raise self.error(f"{where} must be a whole number, got {kind_of(value)}", d, key, where, expected)
        if (low is not None and number < low) or (high is not None and number > high):
            raise self.error(f"{where} is {schema.excerpt(value)}, out of range", d, key, where, expected)
        return int(number) if integer else number

    def text(self, d: Mapping, key: Any, where: str, default: Any = ...) -> str:
        if not _has(d, key):
            if default is ...:
                raise self.error(f"missing key {key!r}", d, None, where, "text")
            return default
        value = d[key]
        if not isinstance(value, str):
            raise self.error(f"{where} must be text, got {kind_of(value)}", d, key, where, "text")
        return value

    def choice(self, d: Mapping, key: Any, where: str, choices, default: Any = ...) -> str:
        value = self.text(d, key, where, default)
        if value not in choices:
            raise self.error(
                f"{where} is {schema.excerpt(value)}", d, key, where, "one of " + ", ".join(choices)
            )
        return value

    def flag(self, d: Mapping, key: Any, where: str, default: bool) -> bool:
        value = d.get(key, default)
        if not isinstance(value, bool):
            raise self.error(
                f"{where} must be true or false, got {kind_of(value)}", d, key, where, "true or false"
            )
        return value


def read_file_bytes(path: Path, what: str) -> bytes:
    """The bytes of the ``what`` file ("study file", "fit file") at ``path``, at most
    ``storage.MAX_FILE_BYTES``."""
    try:
        info = path.stat()
    except FileNotFoundError:
        raise VMFileError("file not found", path, expected=f"an existing {what}") from None
    except OSError as exc:
        raise VMFileError(f"cannot read the file: {exc.strerror or exc}", path) from None
    if stat.S_ISDIR(info.st_mode):
        raise VMFileError("this is a folder, not a file", path, expected=f"a {what} (YAML)")
    if not stat.S_ISREG(info.st_mode):
        raise VMFileError("not a regular file (a device, pipe or socket)", path, expected=f"a {what} on disk")
    limit = storage.MAX_FILE_BYTES
    if info.st_size > limit:
        raise VMFileError(
            f"file is {info.st_size / 2**20:.1f} MB, larger than the {limit // 2**20} MB limit",
            path,
            expected=f"a {what} of normal size (a few kB)",
        )
    try:
        with path.open("rb") as handle:
            data = handle.read(limit + 1)
    except OSError as exc:
        raise VMFileError(f"cannot read the file: {exc.strerror or exc}", path) from None
    if len(data) > limit:
        raise VMFileError(f"file is larger than the {limit // 2**20} MB limit", path)
    return data


def decode(data: bytes, path: Path | None) -> str:
    """``data`` as UTF-8 text."""
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise VMFileError(f"not UTF-8 text (byte {exc.start})", path, expected="a UTF-8 YAML file") from None


def read_text(path: str | Path, what: str) -> tuple[str, Path, str]:
    """(text, resolved path, sha256 of the bytes) of the ``what`` file at ``path``."""
    p = Path(path)
    data = read_file_bytes(p, what)
    return decode(data, p), p.resolve(), hashlib.sha256(data).hexdigest()


def check_text_size(text: str, path: Path | None, what: str) -> None:
    """Refuse a text larger than a file may be."""
    if len(text.encode("utf-8", errors="replace")) > storage.MAX_FILE_BYTES:
        raise VMFileError("text is larger than the size limit", path, expected=f"a {what} of normal size")


def parse_yaml(text: str, path: Path | None, file_format: str, what: str) -> Any:
    """The YAML document of a ``what`` file whose ``format`` key is ``file_format``, parsed with the
    databases' safe loader (mappings and lists carry their line numbers)."""
    try:
        return yaml.load(text, Loader=storage._Loader)
    except RecursionError:
        raise VMFileError("not readable: nested too deeply", path, expected=f"a {what}") from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else None
        problem = schema.excerpt(exc.problem or str(exc), 120)
        if f"format: {file_format}" not in text[:20000]:
            name = what.removesuffix(" file")
            raise VMFileError(
                f"not a VM Studio {name} file (not readable as YAML)", path, line, expected=f"a {what}"
            ) from None
        raise VMFileError(
            f"not readable as YAML: {problem}", path, line, expected="well-formed YAML (no anchors or tags)"
        ) from None
    except (yaml.YAMLError, ValueError, TypeError, OverflowError, KeyError, IndexError, AttributeError):
        raise VMFileError("not readable as YAML", path, expected=f"a {what} (well-formed YAML)") from None


def document(
    r: Reader, data: Any, file_format: str, version: int, what: str, top_keys: Iterable[str]
) -> Mapping:
    """The top-level mapping of a ``what`` file, its ``format``, ``version`` and keys checked."""
    path, name = r.path, what.removesuffix(" file")
    if data is None:
        raise VMFileError("the file is empty", path, expected=f"a {what} (format: {file_format})")
    if not isinstance(data, Mapping):
        raise VMFileError(
            f"not a {name} file (the document is not a mapping)",
            path,
            field="the document",
            expected=f"a {what} (format: {file_format})",
        )
    d = data
    if d.get("format") != file_format:
        if "format" not in d:
            raise r.error(f"not a {name} file (no key 'format')", d, None, "format", f"format: {file_format}")
        raise r.error(
            f"not a {name} file (another 'format')", d, "format", "format", f"format: {file_format}"
        )
    found = r.number(d, "version", "version", integer=True)
    if found != version:
        raise r.error(f"version {found} is not supported", d, "version", "version", f"version: {version}")
    r.keys(d, tuple(top_keys), "")
    return d
