"""Writes a reference PMX model with pypmxvmd: the bones of a NAME.rig.json that
examples/vmd_fixtures.rs wrote (MMD's standard bones on Pirouette's human, in MMD's rest stance),
with their parents, rest positions and leg IK chains, and no mesh. `pirouette export --pmx` then
retargets onto it, and replay.py plays the VMD on it.

Usage: python tests/mmd/make_pmx.py human_groove.rig.json OUT.pmx
"""

import json
import math
import sys

import pmx_io
from pypmxvmd.common.models.pmx import BoneFlags, PmxModel


def main():
    rig_path, out = sys.argv[1], sys.argv[2]
    with open(rig_path, encoding="utf-8") as f:
        rig = json.load(f)
    chains = {c["bone"]: c for c in rig["ik"]}
    model = PmxModel()
    model.header.name_jp = "pirouette reference"
    model.header.name_en = "pirouette reference"
    model.header.comment_jp = "standard bones only"
    for i, b in enumerate(rig["bones"]):
        chain = chains.get(i)
        flags = BoneFlags(
            rotateable=True,
            translateable=b["name"] in ("センター",) or chain is not None,
            ik=chain is not None,
        )
        bone = pmx_io.Bone(
            name_jp=b["name"],
            name_en=b["name"],
            position=list(b["position"]),
            parent_index=b["parent"],
            bone_flags=flags,
            tail=[0.0, 0.0, 0.0],
        )
        if chain is not None:
            bone.ik_target_index = chain["target"]
            bone.ik_loop_count = chain["loops"]
            bone.ik_angle_limit = math.degrees(chain["limit_rad"])
            bone.ik_links = [
                pmx_io.IkLink(
                    bone_index=l["bone"],
                    limit_min=[math.degrees(v) for v in l["limit"][0]] if l["limit"] else None,
                    limit_max=[math.degrees(v) for v in l["limit"][1]] if l["limit"] else None,
                )
                for l in chain["links"]
            ]
        model.bones.append(bone)
    pmx_io.write(model, out)
    back = pmx_io.read(out)
    assert [b.name_jp for b in back.bones] == [b["name"] for b in rig["bones"]]
    print(f"wrote {out}: {len(back.bones)} bones")


if __name__ == "__main__":
    main()
