//! Unit tests of the PLY reader, on small files built here in every encoding.

use super::*;
use std::time::Instant;

const ENCODINGS: [Encoding; 3] = [
    Encoding::Ascii,
    Encoding::BinaryLittleEndian,
    Encoding::BinaryBigEndian,
];

/// One value of a record: its PLY type name and value.
type Val = (&'static str, f64);

fn encode(enc: Encoding, records: &[Vec<Val>]) -> Vec<u8> {
    let mut out = Vec::new();
    for r in records {
        if enc == Encoding::Ascii {
            let words: Vec<String> = r
                .iter()
                .map(|&(ty, v)| {
                    if Scalar::from_name(ty).unwrap().is_integer() {
                        format!("{}", v as i64)
                    } else {
                        format!("{v}")
                    }
                })
                .collect();
            out.extend(words.join(" ").bytes());
            out.push(b'\n');
            continue;
        }
        let le = enc == Encoding::BinaryLittleEndian;
        for &(ty, v) in r {
            macro_rules! put {
                ($t:ty) => {{
                    let x = v as $t;
                    out.extend(if le { x.to_le_bytes() } else { x.to_be_bytes() });
                }};
            }
            match Scalar::from_name(ty).unwrap() {
                Scalar::I8 => put!(i8),
                Scalar::U8 => put!(u8),
                Scalar::I16 => put!(i16),
                Scalar::U16 => put!(u16),
                Scalar::I32 => put!(i32),
                Scalar::U32 => put!(u32),
                Scalar::F32 => put!(f32),
                Scalar::F64 => put!(f64),
            }
        }
    }
    out
}

fn ply(enc: Encoding, body: &str, records: &[Vec<Val>]) -> Vec<u8> {
    let name = match enc {
        Encoding::Ascii => "ascii",
        Encoding::BinaryLittleEndian => "binary_little_endian",
        Encoding::BinaryBigEndian => "binary_big_endian",
    };
    let mut out =
        format!("ply\nformat {name} 1.0\ncomment built by a test\n{body}end_header\n").into_bytes();
    out.extend(encode(enc, records));
    out
}

fn read(bytes: &[u8]) -> Result<Mesh, ReadError> {
    parse(bytes, Path::new("test.ply")).and_then(|m| crate::io::check(m, Path::new("test.ply")))
}

fn err(bytes: &[u8]) -> String {
    let e = read(bytes).unwrap_err().to_string();
    assert!(e.starts_with("test.ply: "), "{e}");
    e
}

const RICH_HEADER: &str = "element vertex 5
property float x
property float y
property float z
property float nx
property float ny
property float nz
property uchar red
property uchar green
property uchar blue
property float quality
property double wetness
property list uchar int vertex_refs
element edge 2
property int vertex1
property int vertex2
property list ushort float weights
element face 2
property uchar flags
property list uchar int vertex_indices
property float area
";

fn rich_records() -> Vec<Vec<Val>> {
    let pts = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.5, 0.5, 1.25],
    ];
    let mut recs: Vec<Vec<Val>> = Vec::new();
    for (i, p) in pts.iter().enumerate() {
        let mut r: Vec<Val> = vec![("float", p[0]), ("float", p[1]), ("float", p[2])];
        r.extend([("float", 0.0), ("float", 0.0), ("float", 1.0)]);
        r.extend([("uchar", 255.0), ("uchar", 51.0 * i as f64), ("uchar", 0.0)]);
        r.extend([
            ("float", i as f64 * 0.25),
            ("double", 1.0 - i as f64 * 0.125),
        ]);
        // A list on vertices, of a varying length, that the reader skips.
        r.push(("uchar", (i % 3) as f64));
        r.extend((0..i % 3).map(|k| ("int", k as f64)));
        recs.push(r);
    }
    recs.push(vec![
        ("int", 0.0),
        ("int", 1.0),
        ("ushort", 2.0),
        ("float", 0.5),
        ("float", 0.5),
    ]);
    recs.push(vec![("int", 1.0), ("int", 2.0), ("ushort", 0.0)]);
    recs.push(vec![
        ("uchar", 7.0),
        ("uchar", 4.0),
        ("int", 0.0),
        ("int", 1.0),
        ("int", 2.0),
        ("int", 3.0),
        ("float", 1.0),
    ]);
    recs.push(vec![
        ("uchar", 0.0),
        ("uchar", 3.0),
        ("int", 0.0),
        ("int", 1.0),
        ("int", 4.0),
        ("float", 0.5),
    ]);
    recs
}

#[test]
fn one_mesh_reads_the_same_in_every_encoding() {
    let meshes: Vec<Mesh> = ENCODINGS
        .iter()
        .map(|&e| read(&ply(e, RICH_HEADER, &rich_records())).unwrap())
        .collect();
    let m = &meshes[0];
    assert_eq!(m.positions.len(), 5);
    assert_eq!(m.positions[4], DVec3::new(0.5, 0.5, 1.25));
    assert_eq!(m.triangles.len(), 3);
    assert_eq!(m.source_polygons, 2);
    assert_eq!(m.triangles[2], [0, 1, 4]);
    assert_eq!(m.normals.as_ref().unwrap()[3], Vec3::Z);
    let colors = m.colors.as_ref().unwrap();
    assert_eq!(colors[0], Vec3::new(1.0, 0.0, 0.0));
    assert!((colors[2].y - 102.0 / 255.0).abs() < 1e-7);
    let names: Vec<&str> = m.attributes.keys().map(String::as_str).collect();
    assert_eq!(names, ["quality", "wetness"]);
    assert_eq!(m.attributes["quality"], [0.0, 0.25, 0.5, 0.75, 1.0]);
    assert_eq!(m.attributes["wetness"], [1.0, 0.875, 0.75, 0.625, 0.5]);
    assert_eq!(m.provenance.format, MeshFormat::Ply);
    assert_eq!(m.provenance.up_axis, UpAxis::Y);
    for other in &meshes[1..] {
        assert_eq!(other, m);
    }
}

#[test]
fn every_scalar_type_and_alias() {
    let body = "element vertex 2
property char x
property uint16 y
property float64 z
property int8 a_i8
property uchar a_u8
property short a_i16
property ushort a_u16
property int32 a_i32
property uint a_u32
property float32 a_f32
property double a_f64
element face 1
property list uint32 ushort vertex_index
";
    let v = |x: f64, s: f64| -> Vec<Val> {
        vec![
            ("char", x),
            ("uint16", 65535.0 * s),
            ("float64", 0.1 * x),
            ("int8", -128.0 * s),
            ("uchar", 255.0 * s),
            ("short", -32768.0 * s),
            ("ushort", 65535.0 * s),
            ("int32", -2147483648.0 * s),
            ("uint", 4294967295.0 * s),
            ("float32", -1.5 * s),
            ("double", 1e300 * s),
        ]
    };
    let recs = vec![
        v(-3.0, 1.0),
        v(5.0, 0.0),
        vec![
            ("uint32", 3.0),
            ("ushort", 0.0),
            ("ushort", 1.0),
            ("ushort", 0.0),
        ],
    ];
    for enc in ENCODINGS {
        let m = read(&ply(enc, body, &recs)).unwrap();
        assert_eq!(
            m.positions[0],
            DVec3::new(-3.0, 65535.0, -0.1 * 3.0),
            "{enc:?}"
        );
        assert_eq!(m.positions[1], DVec3::new(5.0, 0.0, 0.5), "{enc:?}");
        let a = &m.attributes;
        assert_eq!(a["a_i8"][0], -128.0);
        assert_eq!(a["a_u8"][0], 255.0);
        assert_eq!(a["a_i16"][0], -32768.0);
        assert_eq!(a["a_u16"][0], 65535.0);
        assert_eq!(a["a_i32"][0], -2147483648.0);
        assert_eq!(a["a_u32"][0], 4294967295.0);
        assert_eq!(a["a_f32"], [-1.5, 0.0]);
        assert_eq!(a["a_f64"][0], f32::INFINITY, "1e300 does not fit an f32");
        assert_eq!(m.triangles, [[0, 1, 0]]);
    }
}

#[test]
fn float_and_rgb_colors_are_kept_as_stored() {
    let body = "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
                property float r\nproperty float g\nproperty float b\nproperty uchar alpha\n\
                element face 1\nproperty list uchar uint vertex_indices\n";
    let recs = vec![
        vec![
            ("float", 0.0),
            ("float", 0.0),
            ("float", 0.0),
            ("float", 0.25),
            ("float", 2.0),
            ("float", 0.0),
            ("uchar", 128.0),
        ],
        vec![
            ("float", 1.0),
            ("float", 0.0),
            ("float", 0.0),
            ("float", 0.0),
            ("float", 0.0),
            ("float", 0.0),
            ("uchar", 0.0),
        ],
        vec![
            ("float", 0.0),
            ("float", 1.0),
            ("float", 0.0),
            ("float", 0.0),
            ("float", 0.0),
            ("float", 1.0),
            ("uchar", 255.0),
        ],
        vec![("uchar", 3.0), ("uint", 0.0), ("uint", 1.0), ("uint", 2.0)],
    ];
    let m = read(&ply(Encoding::BinaryBigEndian, body, &recs)).unwrap();
    assert_eq!(m.colors.unwrap()[0], Vec3::new(0.25, 2.0, 0.0));
    assert_eq!(m.attributes["alpha"], [128.0, 0.0, 255.0]);
    assert!(m.normals.is_none());
}

#[test]
fn tristrips_with_restarts_and_alternating_winding() {
    // A zigzag strip in the z = 0 plane: 0 1 2 3, then a second strip with a
    // joining (degenerate) pair at its end.
    let body = "element vertex 8\nproperty float x\nproperty float y\nproperty float z\n\
                element tristrips 1\nproperty list int int vertex_indices\n";
    let mut recs: Vec<Vec<Val>> = [
        [0.0, 0.0],
        [0.0, 1.0],
        [1.0, 0.0],
        [1.0, 1.0],
        [3.0, 0.0],
        [3.0, 1.0],
        [4.0, 0.0],
        [4.0, 1.0],
    ]
    .iter()
    .map(|p| vec![("float", p[0]), ("float", p[1]), ("float", 0.0)])
    .collect();
    let strip = [0, 1, 2, 3, -1, 4, 5, 6, 6, 7];
    let mut r: Vec<Val> = vec![("int", strip.len() as f64)];
    r.extend(strip.iter().map(|&i| ("int", i as f64)));
    recs.push(r);
    for enc in ENCODINGS {
        let m = read(&ply(enc, body, &recs)).unwrap();
        assert_eq!(m.triangles, [[0, 1, 2], [1, 3, 2], [4, 5, 6]], "{enc:?}");
        assert_eq!(m.source_polygons, 3);
        for t in &m.triangles {
            let p = t.map(|i| m.positions[i as usize]);
            let n = (p[1] - p[0]).cross(p[2] - p[0]);
            assert!(n.z < 0.0, "all strip triangles face the same way: {t:?}");
        }
    }
}

#[test]
fn a_header_claiming_1e12_vertices_is_refused_at_once() {
    for enc in ENCODINGS {
        let mut bytes = ply(
            enc,
            "element vertex 1000000000000\nproperty float x\nproperty float y\nproperty float z\n\
             element face 1\nproperty list uchar int vertex_indices\n",
            &[],
        );
        bytes.extend([b'0'; 64]);
        let t = Instant::now();
        let e = err(&bytes);
        assert!(t.elapsed().as_millis() < 500, "took {:?}", t.elapsed());
        assert!(
            e.contains("line 4") && e.contains("1000000000000 records"),
            "{e}"
        );
    }
}

#[test]
fn unknown_elements_with_lists_are_skipped() {
    // Elements before and after the vertices, with lists of every length.
    let body = "element material 2\nproperty list uchar double coefs\nproperty ushort id\n\
                element vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
                element face 1\nproperty list uchar int vertex_indices\n\
                element camera 1\nproperty list int uchar name\n";
    let mut recs: Vec<Vec<Val>> = vec![
        vec![
            ("uchar", 2.0),
            ("double", 0.5),
            ("double", 7.0),
            ("ushort", 1.0),
        ],
        vec![("uchar", 0.0), ("ushort", 2.0)],
    ];
    for p in [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]] {
        recs.push(vec![("float", p[0]), ("float", p[1]), ("float", 2.0)]);
    }
    recs.push(vec![
        ("uchar", 3.0),
        ("int", 2.0),
        ("int", 1.0),
        ("int", 0.0),
    ]);
    recs.push(vec![
        ("int", 3.0),
        ("uchar", 65.0),
        ("uchar", 66.0),
        ("uchar", 67.0),
    ]);
    for enc in ENCODINGS {
        let m = read(&ply(enc, body, &recs)).unwrap();
        assert_eq!(m.positions[1], DVec3::new(1.0, 0.0, 2.0), "{enc:?}");
        assert_eq!(m.triangles, [[2, 1, 0]]);
        assert!(m.attributes.is_empty());
    }
}

const TRI_HEADER: &str = "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
                          element face 1\nproperty list uchar int vertex_indices\n";

fn tri_records(third: [f64; 3], face: [f64; 3]) -> Vec<Vec<Val>> {
    let mut recs: Vec<Vec<Val>> = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], third]
        .iter()
        .map(|p| vec![("float", p[0]), ("float", p[1]), ("float", p[2])])
        .collect();
    recs.push(vec![
        ("uchar", 3.0),
        ("int", face[0]),
        ("int", face[1]),
        ("int", face[2]),
    ]);
    recs
}

/// Byte offset where the data of a file built by [`ply`] starts.
fn data_start(enc: Encoding, body: &str) -> usize {
    ply(enc, body, &[]).len()
}

#[test]
fn binary_errors_name_the_byte_offset() {
    let enc = Encoding::BinaryLittleEndian;
    let start = data_start(enc, TRI_HEADER);
    let face_at = start + 36;
    let cases: Vec<(Vec<u8>, String, &str)> = vec![
        (
            ply(
                enc,
                TRI_HEADER,
                &tri_records([0.0, 1.0, 0.0], [0.0, 1.0, 3.0]),
            ),
            format!("byte {face_at}"),
            "vertex index 3 is out of range",
        ),
        (
            ply(
                enc,
                TRI_HEADER,
                &tri_records([0.0, 1.0, 0.0], [0.0, -1.0, 2.0]),
            ),
            format!("byte {face_at}"),
            "out of range",
        ),
        (
            ply(
                enc,
                TRI_HEADER,
                &tri_records([f64::NAN, 1.0, 0.0], [0.0, 1.0, 2.0]),
            ),
            format!("byte {}", start + 24),
            "vertex 2 has a non-finite position",
        ),
        (
            ply(
                enc,
                TRI_HEADER,
                &tri_records([0.0, f64::INFINITY, 0.0], [0.0, 1.0, 2.0]),
            ),
            format!("byte {}", start + 24),
            "non-finite",
        ),
        {
            // The face list says 3 items but the file ends after 2.
            let mut b = ply(
                enc,
                TRI_HEADER,
                &tri_records([0.0, 1.0, 0.0], [0.0, 1.0, 2.0]),
            );
            b.truncate(b.len() - 4);
            (
                b,
                format!("byte {}", face_at),
                "claims 3 items but only 8 bytes",
            )
        },
        {
            // A vertex list property eats the bytes the last vertex needs.
            let body = "element vertex 2\nproperty list uchar float w\nproperty float x\n\
                        property float y\nproperty float z\n\
                        element face 1\nproperty list uchar int vertex_indices\n";
            let recs = vec![
                vec![
                    ("uchar", 3.0),
                    ("float", 0.0),
                    ("float", 0.0),
                    ("float", 0.0),
                    ("float", 0.0),
                    ("float", 0.0),
                    ("float", 0.0),
                ],
                vec![("uchar", 0.0), ("float", 0.0)],
            ];
            let s = data_start(enc, body);
            (
                ply(enc, body, &recs),
                format!("byte {}", s + 30),
                "truncated",
            )
        },
    ];
    for (bytes, place, what) in cases {
        let e = err(&bytes);
        assert!(
            e.contains(&place) && e.contains(what),
            "want {place} / {what}: {e}"
        );
    }
    // Cutting fixed-size vertex records short is caught from the header.
    let mut b = ply(
        enc,
        TRI_HEADER,
        &tri_records([0.0, 1.0, 0.0], [0.0, 1.0, 2.0]),
    );
    b.truncate(start + 20);
    let e = err(&b);
    assert!(
        e.contains("line 4") && e.contains("20 bytes after its header"),
        "{e}"
    );
}

#[test]
fn ascii_errors_name_the_line() {
    let a = Encoding::Ascii;
    // The header takes 10 lines; vertices are on lines 11-13, the face on 14.
    let good = ply(
        a,
        TRI_HEADER,
        &tri_records([0.0, 1.0, 0.0], [0.0, 1.0, 2.0]),
    );
    assert!(read(&good).is_ok());
    let text = String::from_utf8(good).unwrap();
    let cases: Vec<(String, &str, &str)> = vec![
        (
            text.replace("3 0 1 2", "3 0 1 5"),
            "line 14",
            "vertex index 5 is out of range",
        ),
        (
            text.replace("0 1 0\n", "nan 1 0\n"),
            "line 13",
            "non-finite",
        ),
        (
            text.replace("0 1 0\n", "0 inf 0\n"),
            "line 13",
            "non-finite",
        ),
        (
            text.replace("0 1 0\n", "0 1 0 7\n"),
            "line 13",
            "the line has 4 values",
        ),
        (
            text.replace("0 1 0\n", "0 1\n"),
            "line 13",
            "header describes more",
        ),
        (
            text.replace("0 1 0\n", "0 one 0\n"),
            "line 13",
            "\"one\" is not a value",
        ),
        (
            text.replace("3 0 1 2", "2 0 1"),
            "line 14",
            "face has 2 corners",
        ),
        (
            text.replace("3 0 1 2", "-3 0 1 2"),
            "line 14",
            "negative length",
        ),
        (
            text.replace("3 0 1 2\n", ""),
            "line 8",
            "element face claims 1 records",
        ),
        (
            text.replace("3 0 1 2\n", "\n\n\n"),
            "line 16",
            "ends before this record",
        ),
        (
            text.replace("property float y", "property float32x y"),
            "line 6",
            "unknown property type \"float32x\"",
        ),
        (
            text.replace("property float y", "property list float int y"),
            "line 6",
            "non-integer count type",
        ),
        (
            text.replace("property float y", "property float x"),
            "line 6",
            "property x twice",
        ),
        (
            text.replace("property float y\n", ""),
            "line 4",
            "no scalar property y",
        ),
        (
            text.replace("format ascii 1.0", "format ascii"),
            "line 2",
            "bad format line",
        ),
        (
            text.replace("format ascii 1.0", "format binary 1.0"),
            "line 2",
            "bad format \"binary\"",
        ),
        (
            text.replace("format ascii 1.0\n", ""),
            "line 9",
            "no format line",
        ),
        (text.replace("ply\n", "plyx\n"), "line 1", "not a PLY file"),
        (
            text[..text.find("end_header").unwrap()].to_string(),
            "line 9",
            "without an end_header",
        ),
        (
            text.replace("element face 1", "element face x"),
            "line 8",
            "bad count \"x\"",
        ),
        (
            text.replace("vertex_indices", "corners"),
            "line 8",
            "no list property vertex_indices or vertex_index",
        ),
        (
            text.replace("element face", "element polyline"),
            "test.ply: unsupported: ",
            "no face or tristrips",
        ),
        (
            text.replace("element vertex", "element point"),
            "line 10",
            "no vertex element",
        ),
        (
            text.replace("comment", "remark"),
            "line 3",
            "unknown header keyword",
        ),
    ];
    for (t, place, what) in cases {
        let e = err(t.as_bytes());
        assert!(
            e.contains(place) && e.contains(what),
            "want {place} / {what}: {e}"
        );
    }
}

#[test]
fn crlf_headers_and_data_are_read() {
    let text = String::from_utf8(ply(
        Encoding::Ascii,
        TRI_HEADER,
        &tri_records([0.0, 1.0, 0.0], [0.0, 1.0, 2.0]),
    ))
    .unwrap()
    .replace('\n', "\r\n");
    let m = read(text.as_bytes()).unwrap();
    assert_eq!(m.triangles, [[0, 1, 2]]);
    assert_eq!(m.positions[2], DVec3::new(0.0, 1.0, 0.0));
}
