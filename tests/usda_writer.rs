//! The .usda writer against Pixar's usd-core: a stage with every value type,
//! time samples, a connection, relationships with one and several targets
//! and each specifier is opened by usd-core (`tests/scripts/usda_dump.py`),
//! every value comes back bit for bit, and `UsdValidation` with all
//! registered validators reports nothing.

mod common;

use common::{run_python, script, tools_python};
use serde_json::{json, Value as Json};
use stoneweather::io::usda::{Attribute, Prim, Relationship, Specifier, Stage, Value, ValueType};
use stoneweather::mesh::UpAxis;

/// `value` encoded as `usda_dump.py` encodes what usd-core read.
fn encode(value: &Value) -> Json {
    let f = |x: &f32| json!(x.to_bits());
    let t = |v: &[f32]| Json::Array(v.iter().map(f).collect());
    match value {
        Value::Bool(b) => json!(b),
        Value::Int(i) => json!(i),
        Value::Float(x) => f(x),
        Value::Double(x) => json!(x.to_bits().to_string()),
        Value::Token(s) | Value::String(s) | Value::Asset(s) => json!(s),
        Value::Float2(v) => t(v),
        Value::Float3(v)
        | Value::Color3f(v)
        | Value::Vector3f(v)
        | Value::Normal3f(v)
        | Value::Point3f(v) => t(v),
        Value::IntArray(v) => json!(v),
        Value::FloatArray(v) => t(v),
        Value::TokenArray(v) => json!(v),
        Value::Float2Array(v) | Value::TexCoord2fArray(v) => {
            Json::Array(v.iter().map(|x| t(x)).collect())
        }
        Value::Float3Array(v)
        | Value::Point3fArray(v)
        | Value::Normal3fArray(v)
        | Value::Vector3fArray(v)
        | Value::Color3fArray(v) => Json::Array(v.iter().map(|x| t(x)).collect()),
    }
}

/// Finite `f32`s spread over every exponent (a fixed xorshift), with the
/// awkward ones in front: subnormals, the extremes, signed zero.
fn awkward_floats(n: usize) -> Vec<f32> {
    let mut v = vec![
        0.0,
        -0.0,
        0.1,
        1.0 / 3.0,
        f32::MAX,
        f32::MIN,
        f32::MIN_POSITIVE,
        f32::from_bits(1),
        1e-40,
        16_777_217.0,
        -7.5e-12,
        0.8,
    ];
    let mut s: u32 = 0x9E37_79B9;
    while v.len() < n {
        s ^= s << 13;
        s ^= s >> 17;
        s ^= s << 5;
        let x = f32::from_bits(s);
        if x.is_finite() {
            v.push(x);
        }
    }
    v
}

fn every_type() -> Vec<Value> {
    let fl = awkward_floats(3000);
    let v3: Vec<[f32; 3]> = fl.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    let v2: Vec<[f32; 2]> = fl.chunks_exact(2).map(|c| [c[0], c[1]]).collect();
    vec![
        Value::Bool(true),
        Value::Int(-2_147_483_648),
        Value::Float(0.1),
        Value::Double(std::f64::consts::PI),
        Value::Token("a token with \"quotes\"".into()),
        Value::String("back\\slash \"q\" new\nline\ttab é 石 \u{1}".into()),
        Value::Asset("./textures/a@b.png".into()),
        Value::Float2([1.5, -2.25]),
        Value::Float3([1e-40, f32::MAX, -0.0]),
        Value::Color3f([0.2, 0.4, 0.6]),
        Value::Vector3f([0.0, 1.0, 0.0]),
        Value::Normal3f([0.0, 0.0, 1.0]),
        Value::Point3f([1.0 / 3.0, 2.0 / 3.0, 1.0]),
        Value::IntArray(vec![0, 1, -1, i32::MAX]),
        Value::FloatArray(fl.clone()),
        Value::TokenArray(vec!["a".into(), "b c".into(), "".into()]),
        Value::Float2Array(v2.clone()),
        Value::TexCoord2fArray(v2[..10].to_vec()),
        Value::Float3Array(v3[..2].to_vec()),
        Value::Point3fArray(v3.clone()),
        Value::Normal3fArray(v3[..5].to_vec()),
        Value::Vector3fArray(v3[5..9].to_vec()),
        Value::Color3fArray(v3[9..20].to_vec()),
    ]
}

fn stage() -> Stage {
    let mut stage = Stage::new(UpAxis::Z, 0.01);
    stage.default_prim = Some("Root".into());
    stage.doc = Some("every value type, \"quoted\"".into());
    stage.start_time_code = Some(0.0);
    stage.end_time_code = Some(10.0);
    stage.time_codes_per_second = Some(24.0);
    let mut values = Prim::def("Scope", "Values");
    for (i, v) in every_type().into_iter().enumerate() {
        values = values.attr(Attribute::new(&format!("v{i}:{}", type_key(&v)), v));
    }
    values = values
        .attr(Attribute::new("uniformToken", Value::Token("u".into())).uniform())
        .attr(
            Attribute::declared("animated", ValueType::Double)
                .sample(0.0, Value::Double(0.1))
                .sample(1.5, Value::Double(-1e300))
                .sample(10.0, Value::Double(5e-324)),
        )
        .attr(
            Attribute::new("both", Value::Float3Array(vec![[1.0; 3]]))
                .sample(2.0, Value::Float3Array(vec![[2.0; 3], [0.1; 3]])),
        )
        .rel(Relationship {
            name: "several".into(),
            custom: true,
            targets: vec![
                "/Root/Looks".into(),
                "/Root/Looks/M/S.outputs:surface".into(),
            ],
        });
    let mesh = Prim::def("Mesh", "Tri")
        .api("MaterialBindingAPI")
        .attr(Attribute::new(
            "points",
            Value::Point3fArray(vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]),
        ))
        .attr(Attribute::new("faceVertexCounts", Value::IntArray(vec![3])))
        .attr(Attribute::new(
            "faceVertexIndices",
            Value::IntArray(vec![0, 1, 2]),
        ))
        .attr(Attribute::new(
            "extent",
            Value::Float3Array(vec![[0.0; 3], [1.0, 1.0, 0.0]]),
        ))
        .attr(
            Attribute::new(
                "primvars:pair",
                Value::FloatArray(vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0]),
            )
            .interpolation("vertex")
            .meta("elementSize", Value::Int(2)),
        )
        .rel(Relationship::new("material:binding", "/Root/Looks/M"));
    let looks = Prim::def("Scope", "Looks").child(
        Prim::def("Material", "M")
            .attr(
                Attribute::declared("outputs:surface", ValueType::Token)
                    .connect("/Root/Looks/M/S.outputs:surface"),
            )
            .child(
                Prim::def("Shader", "S")
                    .attr(
                        Attribute::new("info:id", Value::Token("UsdPreviewSurface".into()))
                            .uniform(),
                    )
                    .attr(Attribute::new(
                        "inputs:diffuseColor",
                        Value::Color3f([0.5, 0.4, 0.3]),
                    ))
                    .attr(Attribute::declared("outputs:surface", ValueType::Token)),
            ),
    );
    stage.root_prims.push(
        Prim::def("Xform", "Root")
            .kind("component")
            .child(values)
            .child(mesh)
            .child(looks),
    );
    let mut class = Prim::def("Xform", "_Base");
    class.specifier = Specifier::Class;
    stage.root_prims.push(class);
    stage
}

/// A namespace segment naming the type (`float3[]` → `float3Array`).
fn type_key(v: &Value) -> String {
    v.value_type().as_str().replace("[]", "Array")
}

#[test]
fn usd_core_reads_back_every_value_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("all.usda");
    // The asset the stage names exists, so the validators can resolve it.
    std::fs::create_dir(dir.path().join("textures")).unwrap();
    std::fs::write(dir.path().join("textures/a@b.png"), b"").unwrap();
    let stage = stage();
    stage.write(&path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(text, stage.to_usda().unwrap(), "the file is the text");
    let out = run_python(&tools_python(), &script("usda_dump.py"), &[&path]);
    let got: Json = serde_json::from_str(&out).unwrap();
    assert_eq!(
        got["validation_errors"],
        json!([]),
        "{}",
        got["validation_errors"]
    );
    let layer = &got["layer"];
    assert_eq!(layer["defaultPrim"], "Root");
    assert_eq!(layer["upAxis"], "Z");
    assert_eq!(layer["metersPerUnit"], json!(0.01f64.to_bits().to_string()));
    assert_eq!(layer["endTimeCode"], json!(10f64.to_bits().to_string()));
    assert_eq!(
        layer["timeCodesPerSecond"],
        json!(24f64.to_bits().to_string())
    );
    assert_eq!(layer["documentation"], "every value type, \"quoted\"");

    let values = &got["prims"]["/Root/Values"]["attributes"];
    for (i, v) in every_type().iter().enumerate() {
        let name = format!("v{i}:{}", type_key(v));
        let a = &values[&name];
        assert_eq!(a["type"], v.value_type().as_str(), "{name}");
        assert!(
            a["default"] == encode(v),
            "{name}: usd-core read {}",
            a["default"]
        );
    }
    assert_eq!(values["uniformToken"]["uniform"], true);
    assert_eq!(values["v0:bool"]["uniform"], false);
    let samples = &values["animated"]["samples"];
    let want: Vec<Json> = [(0.0, 0.1), (1.5, -1e300), (10.0, 5e-324)]
        .iter()
        .map(|(t, v): &(f64, f64)| json!([t.to_bits().to_string(), v.to_bits().to_string()]))
        .collect();
    assert_eq!(samples, &json!(want));
    assert_eq!(values["animated"]["default"], Json::Null);
    let both = &values["both"];
    assert_eq!(both["default"], encode(&Value::Float3Array(vec![[1.0; 3]])));
    assert_eq!(
        both["samples"][0][1],
        encode(&Value::Float3Array(vec![[2.0; 3], [0.1; 3]]))
    );
    assert_eq!(
        got["prims"]["/Root/Values"]["relationships"]["several"],
        json!(["/Root/Looks", "/Root/Looks/M/S.outputs:surface"])
    );

    let mesh = &got["prims"]["/Root/Tri"];
    assert_eq!(mesh["type"], "Mesh");
    assert_eq!(mesh["api_schemas"], json!(["MaterialBindingAPI"]));
    assert_eq!(
        mesh["relationships"]["material:binding"],
        json!(["/Root/Looks/M"])
    );
    assert_eq!(
        mesh["attributes"]["primvars:pair"]["interpolation"],
        "vertex"
    );
    assert_eq!(mesh["attributes"]["primvars:pair"]["elementSize"], 2);
    assert_eq!(got["prims"]["/Root"]["kind"], "component");
    assert_eq!(
        got["prims"]["/Root/Looks/M"]["attributes"]["outputs:surface"]["connections"],
        json!(["/Root/Looks/M/S.outputs:surface"])
    );
    assert_eq!(got["prims"]["/_Base"]["specifier"], "class");
    assert_eq!(got["prims"]["/Root/Values"]["specifier"], "def");
}
