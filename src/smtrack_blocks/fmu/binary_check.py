"""A shared library checked before it is loaded: ``dlopen`` of a truncated
or foreign ELF file can kill the process (SIGBUS) instead of failing, so
the headers are read first and a file that cannot load is an
:class:`~smtrack_blocks.errors.FMUError`."""

from __future__ import annotations

import platform
import struct
import sys
from pathlib import Path

from ..errors import FMUError

__all__ = ["check_shared_library"]

# e_machine of the hosts an FMU binary is built for
_MACHINES = {"x86_64": 62, "amd64": 62, "aarch64": 183, "arm64": 183,
             "i386": 3, "i686": 3, "armv7l": 40}
_ET_DYN, _PT_LOAD = 3, 1


def check_shared_library(path) -> None:
    """Refuse ``path`` unless it is a whole ELF shared library for this
    machine (on Linux; elsewhere nothing is checked).

    Raises
    ------
    FMUError
        Naming the file and what is wrong: not ELF, another word size,
        byte order or machine, not a shared library, or a header table or
        a loadable segment that ends past the end of the file.
    """
    if not sys.platform.startswith("linux"):
        return
    path = Path(path)
    data = path.read_bytes()
    size = len(data)

    def refuse(why: str):
        raise FMUError(f"the FMU's binary {path.name!r} cannot be loaded: "
                       f"{why}")

    if size < 52 or data[:4] != b"\x7fELF":
        refuse(f"it is not an ELF shared library (it starts with "
               f"{data[:4]!r})")
    wide = data[4] == 2
    if wide != (struct.calcsize("P") == 8):
        refuse(f"it is a {64 if wide else 32}-bit library; this Python is "
               f"{struct.calcsize('P') * 8}-bit")
    order = "<" if data[5] == 1 else ">"
    if (order == "<") != (sys.byteorder == "little"):
        refuse("its byte order is not this machine's")
    header = "HHIQQQIHHHHHH" if wide else "HHIIIIIHHHHHH"
    if size < 16 + struct.calcsize(order + header):
        refuse(f"it is truncated: {size} bytes, shorter than an ELF header")
    (e_type, e_machine, _, _, e_phoff, e_shoff, _, _, e_phentsize, e_phnum,
     e_shentsize, e_shnum, _) = struct.unpack_from(order + header, data, 16)
    if e_type != _ET_DYN:
        refuse(f"it is an ELF file of type {e_type}, not a shared library "
               f"(type {_ET_DYN})")
    host = _MACHINES.get(platform.machine().lower())
    if host is not None and e_machine != host:
        refuse(f"it is built for ELF machine {e_machine}, this machine is "
               f"{platform.machine()} ({host})")
    if e_phoff + e_phnum * e_phentsize > size:
        refuse(f"it is truncated: its program headers end at byte "
               f"{e_phoff + e_phnum * e_phentsize}, the file has {size}")
    if e_shoff and e_shoff + e_shnum * e_shentsize > size:
        refuse(f"it is truncated: its section headers end at byte "
               f"{e_shoff + e_shnum * e_shentsize}, the file has {size}")
    segment = "IIQQQQQQ" if wide else "IIIIIIII"
    for k in range(e_phnum):
        fields = struct.unpack_from(order + segment, data,
                                    e_phoff + k * e_phentsize)
        # 64-bit: type, flags, offset, vaddr, paddr, filesz; 32-bit:
        # type, offset, vaddr, paddr, filesz
        p_type = fields[0]
        p_offset, p_filesz = (fields[2], fields[5]) if wide else \
            (fields[1], fields[4])
        if p_type == _PT_LOAD and p_offset + p_filesz > size:
            refuse(f"it is truncated: loadable segment {k} ends at byte "
                   f"{p_offset + p_filesz}, the file has {size}")
