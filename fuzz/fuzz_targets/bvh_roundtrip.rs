//! Fuzz target: a recording made from arbitrary bytes (a built-in skeleton, a few frames of root
//! translations and joint rotation vectors, any finite `f32`) is written as BVH, parsed back with
//! `export::bvh::parse`, and must give the same skeleton, frame time, root positions and joint
//! rotations within the format's precision (4 decimals of centimetres and degrees).
//!
//! Touch this when the BVH writer or reader changes its conventions (units, channel order).

#![no_main]

use std::path::Path;

use glam::{DQuat, DVec3, Vec3};
use libfuzzer_sys::fuzz_target;
use pirouette::export::Recording;
use pirouette::export::bvh::{self, CM_PER_M, Channel};
use pirouette::model::builtin;

/// Reads `f32`s from the fuzz bytes (zeros once they run out; non-finite values become 0).
struct Values<'a>(&'a [u8]);

impl Values<'_> {
    fn next(&mut self) -> f32 {
        let mut b = [0u8; 4];
        let n = self.0.len().min(4);
        b[..n].copy_from_slice(&self.0[..n]);
        self.0 = &self.0[n..];
        let v = f32::from_le_bytes(b);
        if v.is_finite() { v } else { 0.0 }
    }
}

/// Half a unit in the 4th decimal, plus the rounding of a double of this size.
fn tolerance(v: f64) -> f64 {
    5e-5 + v.abs() * 4.0 * f64::EPSILON
}

fuzz_target!(|data: &[u8]| {
    if data.len() < 3 {
        return;
    }
    let names: Vec<&str> = builtin::names().collect();
    let model = builtin::load(names[usize::from(data[0]) % names.len()]).expect("built in");
    let skeleton = model.skeleton;
    let frames = usize::from(data[1] % 6) + 1;
    let fps = f64::from(data[2] % 240) + 1.0;
    let n = skeleton.len();
    let mut values = Values(&data[3..]);
    let mut root_translations = Vec::with_capacity(frames);
    let mut rotations = Vec::with_capacity(frames * n);
    for _ in 0..frames {
        root_translations.push(Vec3::new(values.next(), values.next(), values.next()));
        for _ in 0..n {
            rotations.push(Vec3::new(values.next(), values.next(), values.next()));
        }
    }
    let recording = Recording {
        fps,
        positions: vec![Vec3::ZERO; frames * n],
        skeleton,
        root_translations,
        rotations,
    };
    let text = bvh::write(&recording);
    let parsed = bvh::parse(&text, Path::new("fuzz.bvh")).expect("our own BVH parses");

    assert_eq!(parsed.joints.len(), n);
    assert_eq!(parsed.frame_count(), frames);
    assert!((parsed.frame_time_s - 1.0 / fps).abs() <= 5e-9 + 1e-15);
    let rest = recording.skeleton.rest_positions();
    for (j, joint) in parsed.joints.iter().enumerate() {
        assert_eq!(
            joint.name,
            recording.skeleton.joints()[j]
                .name
                .replace(char::is_whitespace, "_")
        );
        if let Some(p) = recording
            .skeleton
            .parent(pirouette::skeleton::JointId(j as u16))
        {
            assert_eq!(joint.parent, Some(p.index()));
            let offset = (rest[j] - rest[p.index()]).as_dvec3() * CM_PER_M;
            assert!(
                (joint.offset - offset).abs().max_element() <= 1e-3,
                "offset of {j}"
            );
        }
    }
    for f in 0..frames {
        let row = &parsed.motion[f * parsed.channel_count..(f + 1) * parsed.channel_count];
        for (j, joint) in parsed.joints.iter().enumerate() {
            let mut rotation = DQuat::IDENTITY;
            let mut position = DVec3::ZERO;
            for (c, channel) in joint.channels.iter().enumerate() {
                let v = row[joint.first_channel + c];
                match channel {
                    Channel::Xposition => position.x = v,
                    Channel::Yposition => position.y = v,
                    Channel::Zposition => position.z = v,
                    Channel::Xrotation => rotation *= DQuat::from_rotation_x(v.to_radians()),
                    Channel::Yrotation => rotation *= DQuat::from_rotation_y(v.to_radians()),
                    Channel::Zrotation => rotation *= DQuat::from_rotation_z(v.to_radians()),
                }
            }
            if j == 0 {
                let root = (rest[0] + recording.root_translations[f]).as_dvec3() * CM_PER_M;
                for (got, want) in position.to_array().into_iter().zip(root.to_array()) {
                    assert!(
                        (got - want).abs() <= tolerance(want),
                        "root {got} vs {want}"
                    );
                }
            }
            let want = DQuat::from_scaled_axis(recording.rotations[f * n + j].as_dvec3());
            // Angle between the rotations; each of the three angles is off by at most 5e-5°.
            let dot = rotation.dot(want).abs().min(1.0);
            let angle = 2.0 * dot.acos();
            let max_angle_deg = row
                [joint.first_channel..joint.first_channel + joint.channels.len()]
                .iter()
                .fold(0.0f64, |m, v| m.max(v.abs()));
            let limit = (3.0 * tolerance(max_angle_deg)).to_radians() + 1e-7;
            assert!(
                angle <= limit,
                "frame {f} joint {j}: {angle} rad off (limit {limit})"
            );
        }
    }
});
