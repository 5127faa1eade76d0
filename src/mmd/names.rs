//! Names in MMD files: Shift-JIS (Windows code page 932, as MMD writes them) in fixed-size
//! fields padded with NULs — 15 bytes for a bone, 20 for a model or an IK switch.
//!
//! Touch this if a reader shows our names garbled. Encoding refuses a name that does not fit or
//! has a character Shift-JIS lacks (a truncated name would drive another bone, or none); decoding
//! stops at the first NUL, since MMD leaves whatever was in memory after it.

use encoding_rs::SHIFT_JIS;

/// Bytes of a bone name in a VMD keyframe.
pub const BONE_NAME_BYTES: usize = 15;
/// Bytes of the model name in a VMD header.
pub const MODEL_NAME_BYTES: usize = 20;
/// Bytes of a bone name in a VMD IK switch.
pub const IK_NAME_BYTES: usize = 20;

/// A name that cannot be written in a fixed Shift-JIS field.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum NameError {
    /// A character Shift-JIS cannot encode.
    #[error("`{name}` has a character Shift-JIS cannot write")]
    Unencodable {
        /// The name.
        name: String,
    },
    /// Longer than its field.
    #[error("`{name}` takes {bytes} bytes in Shift-JIS; the field holds {field}")]
    TooLong {
        /// The name.
        name: String,
        /// Its length in Shift-JIS.
        bytes: usize,
        /// The field's size.
        field: usize,
    },
}

/// `name` in Shift-JIS, NUL-padded to `field` bytes.
pub fn encode(name: &str, field: usize) -> Result<Vec<u8>, NameError> {
    let (bytes, _, unmappable) = SHIFT_JIS.encode(name);
    if unmappable {
        return Err(NameError::Unencodable {
            name: name.to_owned(),
        });
    }
    if bytes.len() > field {
        return Err(NameError::TooLong {
            name: name.to_owned(),
            bytes: bytes.len(),
            field,
        });
    }
    let mut out = bytes.into_owned();
    out.resize(field, 0);
    Ok(out)
}

/// Length of `name` in Shift-JIS, bytes (`None` if it cannot be encoded).
pub fn encoded_len(name: &str) -> Option<usize> {
    let (bytes, _, unmappable) = SHIFT_JIS.encode(name);
    (!unmappable).then_some(bytes.len())
}

/// The name in a fixed field: Shift-JIS up to the first NUL (bytes Shift-JIS cannot decode become
/// U+FFFD).
pub fn decode(field: &[u8]) -> String {
    let end = field.iter().position(|&b| b == 0).unwrap_or(field.len());
    let (text, _) = SHIFT_JIS.decode_without_bom_handling(&field[..end]);
    text.into_owned()
}
