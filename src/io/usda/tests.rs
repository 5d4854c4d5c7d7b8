//! Unit tests of the writer: the text it makes, what it refuses, and that it
//! is deterministic. usd-core reads the files back in `tests/usda_writer.rs`.

use super::*;

fn sample_stage() -> Stage {
    let mut stage = Stage::new(UpAxis::Z, 0.01);
    stage.default_prim = Some("Root".into());
    stage.doc = Some("a \"quoted\" doc\nline two".into());
    stage.start_time_code = Some(0.0);
    stage.end_time_code = Some(2.0);
    stage.root_prims.push(
        Prim::def("Xform", "Root").kind("component").child(
            Prim::def("Mesh", "M")
                .api("MaterialBindingAPI")
                .attr(Attribute::new(
                    "points",
                    Value::Point3fArray(vec![[0.0, 0.1, 1.0 / 3.0]]),
                ))
                .attr(
                    Attribute::new("primvars:w", Value::FloatArray(vec![0.5]))
                        .interpolation("vertex"),
                )
                .attr(Attribute::new("subdivisionScheme", Value::Token("none".into())).uniform())
                .attr(
                    Attribute::declared("extent", ValueType::Float3Array)
                        .sample(0.0, Value::Float3Array(vec![[0.0; 3], [1.0; 3]]))
                        .sample(2.0, Value::Float3Array(vec![[0.0; 3], [2.0; 3]])),
                )
                .rel(Relationship::new("material:binding", "/Root/Looks/S")),
        ),
    );
    stage
}

#[test]
fn writes_the_expected_text() {
    let text = sample_stage().to_usda().unwrap();
    let want = r#"#usda 1.0
(
    doc = "a \"quoted\" doc\nline two"
    defaultPrim = "Root"
    endTimeCode = 2.0
    metersPerUnit = 0.01
    startTimeCode = 0.0
    upAxis = "Z"
)

def Xform "Root" (
    kind = "component"
)
{
    def Mesh "M" (
        prepend apiSchemas = ["MaterialBindingAPI"]
    )
    {
        point3f[] points = [(0.0, 0.1, 0.33333334)]
        float[] primvars:w = [0.5] (
            interpolation = "vertex"
        )
        uniform token subdivisionScheme = "none"
        float3[] extent.timeSamples = {
            0.0: [(0.0, 0.0, 0.0), (1.0, 1.0, 1.0)],
            2.0: [(0.0, 0.0, 0.0), (2.0, 2.0, 2.0)],
        }
        rel material:binding = </Root/Looks/S>
    }
}
"#;
    assert_eq!(text, want);
}

#[test]
fn same_stage_same_bytes() {
    let a = sample_stage().to_usda().unwrap();
    let b = sample_stage().clone().to_usda().unwrap();
    assert_eq!(a.as_bytes(), b.as_bytes());
    let dir = tempfile::tempdir().unwrap();
    let (p, q) = (dir.path().join("a.usda"), dir.path().join("b.usda"));
    sample_stage().write(&p).unwrap();
    sample_stage().write(&q).unwrap();
    assert_eq!(std::fs::read(&p).unwrap(), std::fs::read(&q).unwrap());
}

#[test]
fn strings_and_assets_are_escaped() {
    let mut stage = Stage::new(UpAxis::Y, 1.0);
    stage.root_prims.push(
        Prim::def("", "P")
            .attr(Attribute::new("s", Value::String("a\\b\"c\nd é".into())))
            .attr(Attribute::new("a", Value::Asset("./x@y.vdb".into())))
            .attr(Attribute::new(
                "t",
                Value::TokenArray(vec!["x\"".into(), "y".into()]),
            )),
    );
    let text = stage.to_usda().unwrap();
    assert!(text.contains(r#"string s = "a\\b\"c\nd é""#), "{text}");
    assert!(text.contains("asset a = @@@./x@y.vdb@@@"), "{text}");
    assert!(text.contains(r#"token[] t = ["x\"", "y"]"#), "{text}");
    assert!(text.contains("def \"P\""), "{text}");
}

#[test]
fn bad_names_are_refused() {
    let bad_prim = |name: &str| {
        let mut s = Stage::new(UpAxis::Y, 1.0);
        s.root_prims.push(Prim::def("Xform", name));
        s.to_usda()
    };
    for name in ["", "1a", "a b", "a\"", "a/b", "a:b", "a.b"] {
        let e = bad_prim(name).unwrap_err();
        assert!(
            matches!(e, UsdWriteError::InvalidName { kind: "prim", .. }),
            "{name}: {e}"
        );
    }
    let bad_attr = |name: &str| {
        let mut s = Stage::new(UpAxis::Y, 1.0);
        s.root_prims
            .push(Prim::def("Xform", "A").attr(Attribute::new(name, Value::Int(1))));
        s.to_usda()
    };
    assert!(bad_attr("primvars:ok").is_ok());
    for name in ["primvars:", "x y", "a\nb", "a.connect", "-x"] {
        assert!(bad_attr(name).is_err(), "{name}");
    }
    let mut s = Stage::new(UpAxis::Y, 1.0);
    s.root_prims
        .push(Prim::def("Xform", "A").rel(Relationship::new("r", "/A/b c")));
    assert!(matches!(
        s.to_usda().unwrap_err(),
        UsdWriteError::InvalidPath { .. }
    ));
    let mut s = Stage::new(UpAxis::Y, 1.0);
    s.root_prims.push(
        Prim::def("Xform", "A")
            .child(Prim::def("", "B"))
            .child(Prim::def("", "B")),
    );
    assert!(matches!(
        s.to_usda().unwrap_err(),
        UsdWriteError::Duplicate { .. }
    ));
    let mut s = Stage::new(UpAxis::Y, 1.0);
    s.default_prim = Some("Nope".into());
    s.root_prims.push(Prim::def("Xform", "A"));
    assert!(matches!(
        s.to_usda().unwrap_err(),
        UsdWriteError::Invalid(_)
    ));
}

#[test]
fn nan_is_refused_naming_the_attribute() {
    let mut s = Stage::new(UpAxis::Y, 1.0);
    s.root_prims.push(
        Prim::def("Xform", "A").child(Prim::def("Mesh", "M").attr(Attribute::new(
            "points",
            Value::Point3fArray(vec![[0.0, f32::NAN, 0.0]]),
        ))),
    );
    let e = s.to_usda().unwrap_err();
    assert!(matches!(e, UsdWriteError::NonFinite { .. }));
    assert!(e.to_string().contains("/A/M.points"), "{e}");
    let mut s = Stage::new(UpAxis::Y, 1.0);
    s.root_prims.push(Prim::def("Xform", "A").attr(
        Attribute::declared("x", ValueType::Double).sample(f64::INFINITY, Value::Double(1.0)),
    ));
    assert!(s.to_usda().unwrap_err().to_string().contains("/A.x"));
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("nan.usda");
    let mut s = Stage::new(UpAxis::Y, f64::NAN);
    s.root_prims.push(Prim::def("Xform", "A"));
    assert!(s.write(&p).is_err());
    assert!(!p.exists());
}

#[test]
fn a_value_of_another_type_is_refused() {
    let mut s = Stage::new(UpAxis::Y, 1.0);
    s.root_prims.push(
        Prim::def("Xform", "A")
            .attr(Attribute::declared("x", ValueType::Float).sample(0.0, Value::Double(1.0))),
    );
    let e = s.to_usda().unwrap_err();
    assert!(
        matches!(
            e,
            UsdWriteError::TypeMismatch {
                expected: "float",
                found: "double",
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn connections_and_several_targets() {
    let mut s = Stage::new(UpAxis::Y, 1.0);
    s.root_prims.push(
        Prim::def("Material", "M")
            .attr(
                Attribute::declared("outputs:surface", ValueType::Token)
                    .connect("/M/S.outputs:surface"),
            )
            .rel(Relationship {
                name: "r".into(),
                custom: true,
                targets: vec!["/M/S".into(), "/M".into()],
            }),
    );
    let text = s.to_usda().unwrap();
    assert!(
        text.contains("    token outputs:surface.connect = </M/S.outputs:surface>\n"),
        "{text}"
    );
    assert!(
        text.contains("    custom rel r = [</M/S>, </M>]\n"),
        "{text}"
    );
}
