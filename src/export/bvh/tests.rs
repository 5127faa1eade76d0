//! Unit tests of the BVH writer and reader: the Euler order, angle unwrapping, and parse errors
//! that name the line.

use super::*;

/// `to_euler(ZXY)` means `Rz · Rx · Ry`, the order the CHANNELS line states.
#[test]
fn euler_order_is_z_x_y() {
    let q = DQuat::from_scaled_axis(DVec3::new(0.3, -1.1, 0.7));
    let (z, x, y) = q.to_euler(EulerRot::ZXY);
    let back = DQuat::from_rotation_z(z) * DQuat::from_rotation_x(x) * DQuat::from_rotation_y(y);
    assert!(back.abs_diff_eq(q, 1e-12) || back.abs_diff_eq(-q, 1e-12));
}

/// Unwrapping keeps an angle within 180° of the previous frame's.
#[test]
fn unwrap_keeps_curves_continuous() {
    let a = unwrap_degrees(
        DVec3::new(-179.0, 10.0, 181.0),
        DVec3::new(179.0, 370.0, -170.0),
    );
    assert!(a.abs_diff_eq(DVec3::new(181.0, 370.0, -179.0), 1e-9), "{a}");
}

/// Bad files are errors naming the file and line.
#[test]
fn errors_name_the_line() {
    let text =
        "HIERARCHY\nROOT a\n{\n\tOFFSET 0 0 0\n\tCHANNELS 3 Xrotation Yrotation Wrotation\n}\n";
    let e = parse(text, Path::new("d.bvh")).unwrap_err().to_string();
    assert_eq!(e, "d.bvh:5: unknown channel `Wrotation`");
    let text = "HIERARCHY\nROOT a\n{\n\tOFFSET 0 0 0\n\tCHANNELS 1 Xrotation\n}\nMOTION\nFrames: 2\nFrame Time: 0.1\n1\n";
    let e = parse(text, Path::new("d.bvh")).unwrap_err().to_string();
    assert!(e.starts_with("d.bvh:10: file ends"), "{e}");
}
