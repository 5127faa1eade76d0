//! Tests of model files: errors name the line of what is wrong and suggest the name meant.

use super::*;
use std::path::Path;

fn error_line(text: &str) -> (usize, String) {
    match parse_model(text, Path::new("bad.toml")) {
        Err(ModelFileError::Invalid { line, message, .. }) => (line, message),
        other => panic!("expected an error, got {other:?}"),
    }
}

const GOOD: &str = r#"name = "t"
[[joints]]
name = "root"
offset = [0.0, 0.0, 0.0]
[[joints]]
name = "tip"
parent = "root"
offset = [0.0, 1.0, 0.0]
"#;

/// Model file errors name the line of the offending entry: unknown parent, cycle, duplicate, NaN.
#[test]
fn model_file_errors_name_the_line() {
    assert!(parse_model(GOOD, Path::new("ok.toml")).is_ok());
    let (line, msg) = error_line(&GOOD.replace("parent = \"root\"", "parent = \"rot\""));
    assert_eq!(line, 7);
    assert!(
        msg.contains("unknown parent `rot`") && msg.contains("did you mean `root`"),
        "{msg}"
    );
    let (line, msg) = error_line(&GOOD.replace("name = \"tip\"", "name = \"root\""));
    assert_eq!(line, 5, "{msg}");
    assert!(msg.contains("duplicate joint name"));
    let (line, msg) =
        error_line(&GOOD.replace("offset = [0.0, 1.0, 0.0]", "offset = [0.0, nan, 0.0]"));
    assert_eq!(line, 8, "{msg}");
    assert!(msg.contains("non-finite offset"));
    let cyclic = format!(
        "{GOOD}[[joints]]\nname = \"x\"\nparent = \"y\"\noffset = [1.0, 0.0, 0.0]\n[[joints]]\nname = \"y\"\nparent = \"x\"\noffset = [1.0, 0.0, 0.0]\n"
    );
    let (line, msg) = error_line(&cyclic);
    assert!(msg.contains("cycle"), "{msg}");
    assert!(line == 9 || line == 13, "{line}");
    let (line, msg) = error_line(&GOOD.replace("offset = [0.0, 1.0, 0.0]", "offset = [0.0, 1.0]"));
    assert_eq!(line, 8, "{msg}");
    let (line, msg) = error_line(&GOOD.replace("name = \"tip\"", "name = \"tip\"\nlenght = 3"));
    assert_eq!(line, 7, "{msg}");
    assert!(msg.contains("lenght"), "{msg}");
}

/// A posture naming a joint the model lacks is an error with the line and a suggestion.
#[test]
fn posture_with_unknown_joint() {
    let text = format!("{GOOD}[[postures]]\nname = \"p\"\njoints = {{ tipp = [0.1, 0.0, 0.0] }}\n");
    let (line, msg) = error_line(&text);
    assert_eq!(line, 11);
    assert!(
        msg.contains("unknown joint `tipp`") && msg.contains("did you mean `tip`"),
        "{msg}"
    );
}
