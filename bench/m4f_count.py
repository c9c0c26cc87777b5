"""Exact instruction counts on Cortex-M4F: an ELF image run in the unicorn
emulator (QEMU's Cortex-M4 core) with a basic-block hook. A call is counted
from its function's first instruction to the return to its caller,
inclusive of callees (as callgrind's inclusive cost). Used by
bench/bench_m4f.py and tests/python/test_m4f_cost.py."""

from __future__ import annotations

import struct
import subprocess
from collections.abc import Mapping
from pathlib import Path

FLASH, RAM, RAM_SIZE = 0x0, 0x20000000, 0x400000
HALT = 0x003FFFF0  # a return address no code occupies


def symbols(elf: Path) -> dict[str, int]:
    """Function symbols of ``elf`` (arm-none-eabi-nm), Thumb bit cleared."""
    out = subprocess.run(
        ["arm-none-eabi-nm", str(elf)], check=True, capture_output=True, text=True
    ).stdout
    syms = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[1] in "Tt":
            syms[parts[2]] = int(parts[0], 16) & ~1
    return syms


def _load_segments(elf: Path):
    data = elf.read_bytes()
    if data[:4] != b"\x7fELF" or data[4] != 1 or data[5] != 1:
        raise ValueError(f"{elf}: not a 32-bit little-endian ELF")
    (phoff,) = struct.unpack_from("<I", data, 28)
    phentsize, phnum = struct.unpack_from("<HH", data, 42)
    segs = []
    for i in range(phnum):
        p_type, off, vaddr, _, filesz, memsz, _, _ = struct.unpack_from(
            "<8I", data, phoff + i * phentsize
        )
        if p_type == 1 and filesz:  # PT_LOAD, at its run address (.data initialised in place)
            segs.append((vaddr, data[off : off + filesz]))
    return segs


def _thumb_count(code: bytes) -> int:
    """Instructions in a run of Thumb-2 code: a halfword whose top five bits
    are 0b11101, 0b11110 or 0b11111 starts a 32-bit instruction."""
    n = i = 0
    while i < len(code):
        hw = code[i] | (code[i + 1] << 8)
        i += 4 if (hw >> 11) in (0x1D, 0x1E, 0x1F) else 2
        n += 1
    return n


def _thumb_slow(code: bytes) -> int:
    """VDIV.F32 and VSQRT.F32 in a run of Thumb-2 code: 14 cycles each on
    Cortex-M4F where most instructions take one (ARM DDI 0439B, 7.2)."""
    n = i = 0
    while i < len(code):
        hw = code[i] | (code[i + 1] << 8)
        if (hw >> 11) in (0x1D, 0x1E, 0x1F):
            hw2 = code[i + 2] | (code[i + 3] << 8)
            if (hw & 0xFFB0) == 0xEE80 and (hw2 & 0x0F50) == 0x0A00:  # VDIV.F32
                n += 1
            elif (hw & 0xFFBF) == 0xEEB1 and (hw2 & 0x0FD0) == 0x0AC0:  # VSQRT.F32
                n += 1
            i += 4
        else:
            i += 2
    return n


def count_calls(
    elf: Path,
    entry: str,
    arg: int,
    marker: str,
    measured: Mapping[int, str],
    limit: int = 2_000_000_000,
    slow: dict[int, list[int]] | None = None,
) -> dict[int, list[int]]:
    """Run ``entry(arg)``; after each ``marker(id)`` call, count every call of
    the function ``measured[id]``. Returns id -> instructions per call; with
    ``slow`` given, fills it with id -> VDIV/VSQRT per call (_thumb_slow)."""
    from unicorn import UC_ARCH_ARM, UC_HOOK_BLOCK, UC_MODE_MCLASS, UC_MODE_THUMB, Uc
    from unicorn import arm_const as a

    syms = symbols(elf)
    uc = Uc(UC_ARCH_ARM, UC_MODE_THUMB | UC_MODE_MCLASS)
    uc.ctl_set_cpu_model(a.UC_CPU_ARM_CORTEX_M4)
    uc.mem_map(FLASH, 0x400000)
    uc.mem_map(RAM, RAM_SIZE)
    image = {}
    for vaddr, blob in _load_segments(elf):
        uc.mem_write(vaddr, blob)
        image[vaddr] = blob
    uc.reg_write(a.UC_ARM_REG_C1_C0_2, uc.reg_read(a.UC_ARM_REG_C1_C0_2) | (0xF << 20))  # CPACR
    uc.reg_write(a.UC_ARM_REG_FPEXC, 1 << 30)
    uc.reg_write(a.UC_ARM_REG_SP, RAM + RAM_SIZE)
    uc.reg_write(a.UC_ARM_REG_LR, HALT | 1)
    uc.reg_write(a.UC_ARM_REG_R0, arg)
    mark = syms[marker]
    targets = {k: syms[v] for k, v in measured.items() if v in syms}
    sizes: dict[tuple, int] = {}
    slows: dict[tuple, int] = {}
    result: dict[int, list[int]] = {k: [] for k in measured}
    if slow is not None:
        slow.update({k: [] for k in measured})
    st = {"case": None, "ret": None, "sp": None, "n": 0, "s": 0}

    def block(uc_, addr, size, _):
        key = (addr, size)
        if key not in sizes:
            code = bytes(uc_.mem_read(addr, size))
            sizes[key], slows[key] = _thumb_count(code), _thumb_slow(code)
        if st["ret"] is not None:
            if addr == st["ret"] and uc_.reg_read(a.UC_ARM_REG_SP) == st["sp"]:
                result[st["case"]].append(st["n"])
                if slow is not None:
                    slow[st["case"]].append(st["s"])
                st["ret"] = None
            else:
                st["n"] += sizes[key]
                st["s"] += slows[key]
                return
        if addr == mark:
            st["case"] = uc_.reg_read(a.UC_ARM_REG_R0)
        elif st["case"] in targets and addr == targets[st["case"]]:
            st["ret"] = uc_.reg_read(a.UC_ARM_REG_LR) & ~1
            st["sp"] = uc_.reg_read(a.UC_ARM_REG_SP)
            st["n"], st["s"] = sizes[key], slows[key]

    uc.hook_add(UC_HOOK_BLOCK, block)
    uc.emu_start(syms[entry] | 1, HALT, count=limit)
    if uc.reg_read(a.UC_ARM_REG_PC) & ~1 != HALT:
        raise RuntimeError(
            f"{elf.name}: stopped at {uc.reg_read(a.UC_ARM_REG_PC):#x}, not the return"
        )
    return result
