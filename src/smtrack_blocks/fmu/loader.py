"""Open an FMU with fmpy: checks, extraction, logging, bound FMI calls.

Everything that can go wrong before a simulation is caught here with a
message naming the file and what is wrong with it: a missing file, a file
that is not an FMU, a broken ``modelDescription.xml``, no binary for this
platform, an interface the FMU does not have, an instantiation that fails.
The FMU's own log messages are collected and carried by :class:`FMUError`.
"""

from __future__ import annotations

import collections
import ctypes
import os
import shutil
import tempfile
import warnings
import weakref
import zipfile
from pathlib import Path

from ..errors import FMUError, FMUStandardWarning
from .binary_check import check_shared_library

__all__ = ["FMUError", "FMUInstance", "open_fmu"]

_STATUS = ("OK", "Warning", "Discard", "Error", "Fatal", "Pending")


def _require_fmpy():
    try:
        import fmpy
    except ImportError:
        raise ImportError("FMU import needs fmpy: pip install "
                          "'smtrack_blocks[fmu]'") from None
    return fmpy


def read_description(path):
    """Check that ``path`` is an FMU for this machine; return its description.

    Raises
    ------
    FileNotFoundError, FMUError
    """
    fmpy = _require_fmpy()
    from fmpy import read_model_description

    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"parameter 'path' = {path!r} must be the path of "
                        f"an .fmu file (a str or path-like)")
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"FMU file {str(path)!r} does not exist")
    if path.is_dir() or not zipfile.is_zipfile(path):
        raise FMUError(f"{str(path)!r} is not an FMU: an FMU is a zip archive "
                       f"holding modelDescription.xml")
    with zipfile.ZipFile(path) as archive:
        if "modelDescription.xml" not in archive.namelist():
            raise FMUError(f"{str(path)!r} is not an FMU: the archive has no "
                           f"modelDescription.xml")
        _check_root(path, archive.read("modelDescription.xml"))
    try:
        description = read_model_description(str(path), validate=False)
    except Exception as exc:   # fmpy raises lxml, ValueError, ... alike
        raise FMUError(f"{str(path)!r} has a broken modelDescription.xml: "
                       f"{exc}") from exc
    _warn_variabilities(path, description)
    platforms = [p for p in fmpy.supported_platforms(str(path))
                 if p != "c-code"]
    if fmpy.platform not in platforms:
        raise FMUError(
            f"{str(path)!r} has no binary for this machine ({fmpy.platform}); "
            f"it has binaries for {platforms or 'no platform'}"
            + (" and C sources you could compile (fmpy.util."
               "compile_platform_binary)" if "c-code" in
               fmpy.supported_platforms(str(path)) else ""))
    return description


def _check_root(path, xml: bytes) -> None:
    """Refuse a description that is not FMI's, or of FMI 1.0, by name
    (fmpy's reader fails on them with messages about its internals)."""
    from xml.etree import ElementTree

    try:
        root = ElementTree.fromstring(xml)
    except ElementTree.ParseError as exc:
        raise FMUError(f"{str(path)!r} has a broken modelDescription.xml: "
                       f"{exc}") from exc
    if root.tag != "fmiModelDescription":
        raise FMUError(f"{str(path)!r} is not an FMU: the root element of "
                       f"its modelDescription.xml is <{root.tag}>, not "
                       f"<fmiModelDescription>")
    version = root.get("fmiVersion", "")
    if version.startswith("1"):
        raise FMUError(f"{str(path)!r} is an FMI {version} FMU: FMI 1.0 is "
                       f"not supported (FMI 2.0 and 3.0 are)")
    if not version.startswith(("2", "3")):
        raise FMUError(f"{str(path)!r}: fmiVersion = {version!r} in its "
                       f"modelDescription.xml; FMI 2.0 and 3.0 are "
                       f"supported")


# the types a continuous variable may have (FMI 2.0 2.2.7, FMI 3.0 2.4.7.4)
_CONTINUOUS_TYPES = {"Real", "Float32", "Float64"}


def _warn_variabilities(path, description) -> None:
    """Warn of variables whose variability the standard forbids for their
    type; fmpy's validator refuses such an FMU, here it loads (it runs as
    if the variable were discrete)."""
    version = description.fmiVersion
    for v in description.modelVariables:
        if v.variability == "continuous" and v.type not in _CONTINUOUS_TYPES:
            warnings.warn(
                f"{str(path)!r}: variable {v.name!r} is of type {v.type} "
                f"with variability='continuous'; FMI {version} allows "
                f"continuous variability for "
                f"{'Real' if version.startswith('2') else 'Float32/Float64'}"
                f" variables only (it is used as discrete)",
                FMUStandardWarning, stacklevel=4)


class FMUInstance:
    """One instantiated FMU (FMI 2.0 or 3.0, ME or CS) with its log.

    Parameters
    ----------
    path : path-like
        The FMU.
    interface : {'ME', 'CS'}
        Which interface to instantiate.
    description : fmpy.model_description.ModelDescription
        Its description (from :func:`read_description`).
    instance_name : str
        Instance name given to the FMU.

    Notes
    -----
    ``fn[name]`` are the raw ctypes functions of the binary, bound once,
    for the per-call hot path; :meth:`check` turns a status into an
    :class:`FMUError` with the log.  The extraction folder is removed when
    the instance is garbage collected.
    """

    def __init__(self, path, interface: str, description, instance_name: str):
        fmpy = _require_fmpy()
        from fmpy import extract

        self.path = str(path)
        self.interface = interface
        self.description = description
        self.version = 3 if description.fmiVersion.startswith("3") else 2
        if self.version == 2 and not description.fmiVersion.startswith("2"):
            raise FMUError(f"{self.path!r} is an FMI {description.fmiVersion} "
                           f"FMU; only FMI 2.0 and 3.0 are supported")
        kind = (description.modelExchange if interface == "ME"
                else description.coSimulation)
        self.log = collections.deque(maxlen=200)
        self.logged = 0           # messages ever logged (the deque drops)
        self._unzip = tempfile.mkdtemp(prefix="smtrack_fmu_import_")
        self._cleanup = weakref.finalize(self, shutil.rmtree, self._unzip,
                                         True)
        extract(self.path, unzipdir=self._unzip)
        token = (description.instantiationToken if self.version == 3
                 else description.guid)
        cls = {(2, "ME"): "FMU2Model", (2, "CS"): "FMU2Slave",
               (3, "ME"): "FMU3Model", (3, "CS"): "FMU3Slave"}[
                   (self.version, interface)]
        module = fmpy.fmi2 if self.version == 2 else fmpy.fmi3
        folder = fmpy.platform if self.version == 2 else fmpy.platform_tuple
        binary = Path(self._unzip, "binaries", folder,
                      kind.modelIdentifier + fmpy.sharedLibraryExtension)
        if binary.is_file():
            check_shared_library(binary)
        # fmpy changes into the binary's folder to load it and does not
        # change back when loading fails; that folder is deleted below
        cwd = os.getcwd()
        try:
            self.fmu = getattr(module, cls)(
                guid=token, unzipDirectory=self._unzip,
                modelIdentifier=kind.modelIdentifier,
                instanceName=instance_name)
        except Exception as exc:
            raise FMUError(f"{self.path!r}: the binary could not be loaded: "
                           f"{exc}") from exc
        finally:
            os.chdir(cwd)
        self.fn = self.fmu._functions
        self._instantiate()
        self.component = self.fmu.component

    # -- logging -----------------------------------------------------------
    def _record(self, status, category, message):
        label = _STATUS[status] if 0 <= status < len(_STATUS) else str(status)
        text = message.decode("utf-8", "replace") if message else ""
        cat = category.decode("utf-8", "replace") if category else ""
        self.log.append(f"[{label}] {cat}: {text}")
        self.logged += 1

    def _instantiate(self):
        from fmpy import calloc, free

        if self.version == 2:
            from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE,
                                   fmi2CallbackFreeMemoryTYPE,
                                   fmi2CallbackFunctions,
                                   fmi2CallbackLoggerTYPE)
            from fmpy.logging import addLoggerProxy

            def logger(env, name, status, category, message):
                self._record(status, category, message)

            callbacks = fmi2CallbackFunctions()
            callbacks.logger = fmi2CallbackLoggerTYPE(logger)
            callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
            callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
            # formats the variadic arguments in C before calling ``logger``
            addLoggerProxy(ctypes.byref(callbacks))
            self._callbacks = callbacks           # keep alive
            call = lambda: self.fmu.instantiate(callbacks=callbacks)
        else:
            def logger(env, status, category, message):
                self._record(status, category, message)

            call = lambda: self.fmu.instantiate(logMessage=logger)
            self._logger = logger
        try:
            call()
        except Exception as exc:
            raise FMUError(f"{self.path!r}: instantiation failed ({exc})",
                           self.log) from exc

    def check(self, status: int, what: str) -> None:
        """Raise :class:`FMUError` if ``status`` is Error or worse."""
        if status > 1:
            label = _STATUS[status] if status < len(_STATUS) else str(status)
            raise FMUError(f"{self.path!r}: {what} returned {label}", self.log)

    def call(self, what: str, method, *args):
        """Call an fmpy method, converting its failure into FMUError."""
        try:
            return method(*args)
        except Exception as exc:
            if isinstance(exc, FMUError):
                raise
            raise FMUError(f"{self.path!r}: {what} failed ({exc})",
                           self.log) from exc

    def free(self) -> None:
        """Free the instance and unload the library (idempotent)."""
        if getattr(self, "fmu", None) is not None and self.component:
            try:
                self.fmu.freeInstance()
            except Exception:
                pass
            self.component = None
        self._cleanup()

    def __del__(self):
        try:
            self.free()
        except Exception:
            pass


def open_fmu(path, interface: str | None, instance_name: str,
             description=None):
    """Read, check and instantiate ``path``; return :class:`FMUInstance`.

    ``interface`` None picks Model Exchange when the FMU has it;
    ``description``: what :func:`read_description` returned for ``path``,
    if the caller has read it already.
    """
    if description is None:
        description = read_description(path)
    have = [k for k, d in (("ME", description.modelExchange),
                           ("CS", description.coSimulation)) if d is not None]
    if interface is None:
        if not have:
            scheduled = getattr(description, "scheduledExecution", None)
            raise FMUError(
                f"{str(path)!r} has neither Model Exchange nor Co-Simulation"
                + ("; Scheduled Execution (its only interface) is not "
                   "supported: python-control has no clocked partitions"
                   if scheduled is not None else ""))
        interface = have[0]
    if interface not in ("ME", "CS"):
        raise ValueError(f"interface = {interface!r} must be 'ME', 'CS' or "
                         f"None")
    if interface not in have:
        raise FMUError(f"{str(path)!r} has no "
                       f"{'Model Exchange' if interface == 'ME' else 'Co-Simulation'}"
                       f" interface; it has {have}")
    return FMUInstance(path, interface, description, instance_name)
