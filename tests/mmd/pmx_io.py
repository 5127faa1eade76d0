"""PMX bones read and written by pypmxvmd 2.7.2, through its complete (Nuthouse01) PMX codec.

pypmxvmd's default PMX reader skips the bones and its default writer stops after the materials,
so the scripts here use `pmx_parser_nuthouse.PmxParserNuthouse`, which handles every section,
with shims for faults of that version: its bone classes leave two abstract methods undefined
(concrete subclasses are supplied), the reader refers to `BoneFlags` without importing it, and
both directions pack records in `struct`'s native alignment, which pads a 1-byte bone index
before the next int (PMX has no padding: standard sizes, little-endian, are used instead).
"""

import struct

from pypmxvmd.common.io.binary_io import BinaryIOHandler
from pypmxvmd.common.models import pmx as pmx_models
from pypmxvmd.common.parsers import pmx_parser_nuthouse


class Bone(pmx_models.PmxBone):
    def to_list(self):
        return [self.name_jp, self.name_en, self.position, self.parent_index]

    def _validate_data(self, parent_list=None):
        pass


class IkLink(pmx_models.PmxBoneIkLink):
    def to_list(self):
        return [self.bone_index, self.limit_min, self.limit_max]

    def _validate_data(self, parent_list=None):
        pass


class _LittleEndian:
    def __getattr__(self, name):
        return getattr(struct, name)

    @staticmethod
    def pack(fmt, *values):
        return struct.pack(_standard(fmt), *values)


def _standard(fmt):
    return fmt if fmt[:1] in "<>!=@" else "<" + fmt


_get_struct = BinaryIOHandler._get_struct.__func__
BinaryIOHandler._get_struct = classmethod(lambda cls, fmt: _get_struct(cls, _standard(fmt)))
pmx_parser_nuthouse.struct = _LittleEndian()
pmx_parser_nuthouse.BoneFlags = pmx_models.BoneFlags
pmx_parser_nuthouse.PmxBone = Bone
pmx_parser_nuthouse.PmxBoneIkLink = IkLink
pmx_models.PmxBone = Bone
pmx_models.PmxBoneIkLink = IkLink


def write(model, path):
    pmx_parser_nuthouse.PmxParserNuthouse().write_file(model, path)


def read(path):
    return pmx_parser_nuthouse.PmxParserNuthouse().parse_file(path)
