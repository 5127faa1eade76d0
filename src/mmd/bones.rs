//! MMD's standard bones: their names, their parents, and which of the built-in human's joints
//! each one follows — the table both the VMD export and the VMD import read.
//!
//! Touch this to carry another joint into MMD. Names are MMD's own (Shift-JIS in files, at most 15
//! bytes): the trunk センター → グルーブ → 上半身 / 下半身, with 上半身2 and 上半身3 (the upper chest,
//! which Unity calls UpperChest) for our three spine joints, and left/right (左/右) 肩 腕 ひじ 手首 for
//! the arms, 足 ひざ 足首 つま先 for the legs, with MMD's full-width digits and ＩＫ where MMD uses
//! them. Our `hand` joint (the knuckles) bends every finger at once, so the first bone of each
//! finger (人指１ 中指１ 薬指１ 小指１) follows it; the fingertips are bones only for their positions.
//! Joints are named as the built-in human names them; other rigs reach these names through
//! [`crate::model::gltf_import::human_joint_for`].

/// What moves a standard bone.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Drive {
    /// Nothing: it keeps its rest relative to its parent (no keys).
    None,
    /// The rotation of the joint of this name.
    Joint(&'static str),
    /// The rotation of the root joint of this name and the whole body's translation (センター).
    Centre(&'static str),
    /// A leg IK bone: keyed at the position and world rotation of the bone of this name (足首).
    LegIk(&'static str),
}

/// Where a standard bone sits at rest.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RestAt {
    /// The origin (the floor under the model).
    Origin,
    /// The rest position of the joint of this name.
    Joint(&'static str),
    /// Halfway between the rest positions of two joints.
    Between(&'static str, &'static str),
}

/// One standard bone.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StandardBone {
    /// MMD's name.
    pub name: &'static str,
    /// Its parent's name (`None` for 全ての親).
    pub parent: Option<&'static str>,
    /// What moves it.
    pub drive: Drive,
    /// Where it sits at rest.
    pub rest: RestAt,
}

const fn bone(
    name: &'static str,
    parent: &'static str,
    drive: Drive,
    rest: RestAt,
) -> StandardBone {
    StandardBone {
        name,
        parent: Some(parent),
        drive,
        rest,
    }
}

use Drive::{Centre, Joint as J, LegIk, None as Free};
use RestAt::{Between, Joint as At, Origin};

/// The root of every standard skeleton (MMD's "mother" bone, never keyed here).
pub const ROOT: &str = "全ての親";
/// The bone that carries the body's translation.
pub const CENTRE: &str = "センター";
/// The leg IK bones and the toe IK bones under them, which the export switches off.
pub const IK_BONES: [&str; 4] = ["左足ＩＫ", "右足ＩＫ", "左つま先ＩＫ", "右つま先ＩＫ"];

/// Every standard bone, parents first (the right side follows the left).
pub const STANDARD: &[StandardBone] = &[
    StandardBone {
        name: ROOT,
        parent: None,
        drive: Free,
        rest: Origin,
    },
    bone(CENTRE, ROOT, Centre("hips"), At("hips")),
    bone("グルーブ", CENTRE, Free, At("hips")),
    bone("下半身", "グルーブ", Free, At("hips")),
    bone("上半身", "グルーブ", J("spine"), At("spine")),
    bone("上半身2", "上半身", J("spine1"), At("spine1")),
    bone("上半身3", "上半身2", J("spine2"), At("spine2")),
    bone("首", "上半身3", J("neck"), At("neck")),
    bone("頭", "首", J("head"), At("head")),
    bone("頭先", "頭", Free, At("head_top")),
    bone("左目", "頭", Free, At("left_eye")),
    bone("右目", "頭", Free, At("right_eye")),
    bone("左肩", "上半身3", J("left_clavicle"), At("left_clavicle")),
    bone("左腕", "左肩", J("left_shoulder"), At("left_shoulder")),
    bone("左ひじ", "左腕", J("left_elbow"), At("left_elbow")),
    bone("左手首", "左ひじ", J("left_wrist"), At("left_wrist")),
    bone("左人指１", "左手首", J("left_hand"), At("left_hand")),
    bone("左人指先", "左人指１", Free, At("left_index")),
    bone("左中指１", "左手首", J("left_hand"), At("left_hand")),
    bone("左中指先", "左中指１", Free, At("left_fingers")),
    bone("左薬指１", "左手首", J("left_hand"), At("left_hand")),
    bone(
        "左薬指先",
        "左薬指１",
        Free,
        Between("left_fingers", "left_pinky"),
    ),
    bone("左小指１", "左手首", J("left_hand"), At("left_hand")),
    bone("左小指先", "左小指１", Free, At("left_pinky")),
    bone("右肩", "上半身3", J("right_clavicle"), At("right_clavicle")),
    bone("右腕", "右肩", J("right_shoulder"), At("right_shoulder")),
    bone("右ひじ", "右腕", J("right_elbow"), At("right_elbow")),
    bone("右手首", "右ひじ", J("right_wrist"), At("right_wrist")),
    bone("右人指１", "右手首", J("right_hand"), At("right_hand")),
    bone("右人指先", "右人指１", Free, At("right_index")),
    bone("右中指１", "右手首", J("right_hand"), At("right_hand")),
    bone("右中指先", "右中指１", Free, At("right_fingers")),
    bone("右薬指１", "右手首", J("right_hand"), At("right_hand")),
    bone(
        "右薬指先",
        "右薬指１",
        Free,
        Between("right_fingers", "right_pinky"),
    ),
    bone("右小指１", "右手首", J("right_hand"), At("right_hand")),
    bone("右小指先", "右小指１", Free, At("right_pinky")),
    bone("左足", "下半身", J("left_hip"), At("left_hip")),
    bone("左ひざ", "左足", J("left_knee"), At("left_knee")),
    bone("左足首", "左ひざ", J("left_ankle"), At("left_ankle")),
    bone("左つま先", "左足首", Free, At("left_toe")),
    bone("右足", "下半身", J("right_hip"), At("right_hip")),
    bone("右ひざ", "右足", J("right_knee"), At("right_knee")),
    bone("右足首", "右ひざ", J("right_ankle"), At("right_ankle")),
    bone("右つま先", "右足首", Free, At("right_toe")),
    bone("左足ＩＫ", ROOT, LegIk("左足首"), At("left_ankle")),
    bone("左つま先ＩＫ", "左足ＩＫ", Free, At("left_toe")),
    bone("右足ＩＫ", ROOT, LegIk("右足首"), At("right_ankle")),
    bone("右つま先ＩＫ", "右足ＩＫ", Free, At("right_toe")),
];

/// The standard bone of this name, in any of the spellings models and motions use (see [`key`]).
pub fn find(name: &str) -> Option<&'static StandardBone> {
    let wanted = key(name);
    STANDARD.iter().find(|b| key(b.name) == wanted)
}

/// A bone name in one spelling for comparison: full-width letters and digits as ASCII
/// (`左足ＩＫ` and `左足IK`, `左人指１` and `左人指1`), and the kanji some models use for MMD's kana
/// (`肘` ひじ, `膝` ひざ, `爪先` つま先, `人差指` 人指).
pub fn key(name: &str) -> String {
    let ascii: String = name
        .trim()
        .chars()
        .map(|c| match c {
            '０'..='９' | 'Ａ'..='Ｚ' | 'ａ'..='ｚ' => {
                char::from_u32(c as u32 - 0xFEE0).unwrap_or(c)
            }
            c => c,
        })
        .collect();
    ascii
        .replace('肘', "ひじ")
        .replace('膝', "ひざ")
        .replace("爪先", "つま先")
        .replace("人差指", "人指")
}
