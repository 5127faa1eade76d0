//! Tests of glTF import's joint naming: which rig joint names (Mixamo, Rigify, VRM, Pirouette's
//! own) stand for which human joint. Whole rigs are imported in `tests/gltf_import.rs`.

use super::human_joint_for;

/// Mixamo, Rigify, VRM and our own joint names map to the human joint they stand for; a tail and
/// a finger the human lacks map to none.
#[test]
fn common_rig_names_map_to_the_human() {
    for (name, want) in [
        ("mixamorig:Hips", Some("hips")),
        ("mixamorig:Spine2", Some("spine2")),
        ("mixamorig:LeftArm", Some("left_shoulder")),
        ("mixamorig:LeftForeArm", Some("left_elbow")),
        ("mixamorig:RightUpLeg", Some("right_hip")),
        ("mixamorig:RightToeBase", Some("right_toe")),
        ("DEF-spine", Some("hips")),
        ("DEF-spine.001", Some("spine")),
        ("DEF-spine.006", Some("head")),
        ("DEF-upper_arm.L", Some("left_shoulder")),
        ("DEF-forearm.R", Some("right_elbow")),
        ("DEF-shin.L", Some("left_knee")),
        ("J_Bip_C_UpperChest", Some("spine2")),
        ("J_Bip_L_LowerArm", Some("left_elbow")),
        ("J_Bip_R_Foot", Some("right_ankle")),
        ("leftUpperArm", Some("left_shoulder")),
        ("left_elbow", Some("left_elbow")),
        ("spine", Some("spine")),
        ("hips", Some("hips")),
        ("tail_base", None),
        ("mixamorig:LeftHandIndex1", None),
    ] {
        assert_eq!(human_joint_for(name), want, "{name}");
    }
}
