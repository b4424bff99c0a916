//! Bad glTF input: every problem is an `Err` with a one-line message naming the file and the
//! element at fault, never a panic.

use pathsweep_core::error::SceneError;
use pathsweep_core::scene::gltf_import::load_gltf;

const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/gltf");

/// Loads a bad file and checks the error's element and that the message is one line that
/// starts with the file path.
fn fails(name: &str, element: &str, message_part: &str) -> SceneError {
    let path = format!("{DATA}/{name}");
    let result = std::panic::catch_unwind(|| load_gltf(&path));
    let result = result.unwrap_or_else(|_| panic!("{name}: the importer panicked"));
    let e = match result {
        Err(e) => e,
        Ok(_) => panic!("{name}: loaded, but should fail"),
    };
    let line = e.to_string();
    assert_eq!(e.file, path, "{line}");
    assert_eq!(e.element, element, "{line}");
    assert!(e.message.contains(message_part), "{name}: {line}");
    assert!(line.starts_with(&format!("{path}: {element}")), "{line}");
    assert!(!line.contains('\n'), "{line}");
    assert!(!line.to_lowercase().contains("panic"), "{line}");
    e
}

#[test]
fn malformed_json() {
    let e = fails("bad_json.gltf", "", "invalid JSON");
    // serde_json says where.
    assert!(e.message.contains("line 1"), "{e}");
}

#[test]
fn required_compression_that_cannot_be_decoded() {
    // (Required but used by no element, as in modes.gltf, it is only a warning.)
    fails("bad_draco_required.gltf", "meshes[0].primitives[0]", "KHR_draco_mesh_compression is not supported, and the file requires it");
}

#[test]
fn missing_file() {
    let path = format!("{DATA}/no_such_file.gltf");
    let e = load_gltf(&path).unwrap_err();
    assert_eq!(e.to_string(), format!("{path}: cannot read the file: No such file"));
}

#[test]
fn missing_bin_buffer() {
    let e = fails("bad_missing_bin.gltf", "buffers[0]", "cannot read 'does_not_exist.bin'");
    assert_eq!(e.message, "cannot read 'does_not_exist.bin': No such file");
}

#[test]
fn buffer_shorter_than_its_byte_length() {
    fails("bad_short_buffer.gltf", "buffers[0]", "but byteLength is");
}

#[test]
fn accessor_past_the_end_of_its_view() {
    // accessors[0] (POSITION) claims 30 vertices of 12 bytes; its view holds 36 bytes.
    let e = fails("bad_accessor_past_end.gltf", "accessors[0]", "runs past the end of bufferViews[0]");
    assert!(e.message.contains("POSITION of meshes[0].primitives[0]"), "{e}");
}

#[test]
fn buffer_view_past_the_end_of_its_buffer() {
    fails("bad_view_past_buffer.gltf", "bufferViews[0]", "runs past the end of buffers[0]");
}

#[test]
fn index_out_of_range() {
    let e = fails("bad_index_out_of_range.gltf", "meshes[0].primitives[0]", "index 5 at position 2");
    assert!(e.message.contains("3 vertices"), "{e}");
}

#[test]
fn position_accessor_that_does_not_exist() {
    // The gltf crate's own validation would index out of bounds here.
    fails("bad_position_index.gltf", "meshes[0].primitives[0].attributes[\"POSITION\"]", "accessors[99] does not exist");
}

#[test]
fn nan_keyframe() {
    let e = fails("bad_nan_keyframe.gltf", "animations[0].samplers[0]", "not finite");
    assert!(e.message.contains("NaN"), "{e}");
}

#[test]
fn unsorted_key_times() {
    fails("bad_unsorted_times.gltf", "animations[0].samplers[0]", "not increasing");
}

#[test]
fn cubic_spline_with_one_value_per_key() {
    fails("bad_cubic_count.gltf", "animations[0].samplers[0]", "expected 6");
}

#[test]
fn node_with_two_parents() {
    fails("bad_two_parents.gltf", "nodes[1].children[0]", "already a child of nodes[0]");
}

#[test]
fn truncated_glb() {
    fails("bad_truncated.glb", "", "not a valid .glb file");
}

#[test]
fn glb_without_its_magic_is_not_read_as_json() {
    let dir = std::env::temp_dir().join(format!("pathsweep-gltf-magic-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut bytes = std::fs::read(format!("{DATA}/triangle.glb")).unwrap();
    bytes[..4].copy_from_slice(b"GLTF");
    let path = dir.join("bad_magic.glb");
    std::fs::write(&path, &bytes).unwrap();
    let e = load_gltf(path.to_str().unwrap()).err().expect("a .glb with a bad magic loads");
    assert_eq!(e.message, "not a valid .glb file: it does not start with the magic bytes \"glTF\"", "{e}");
    // A .glb-named file holding JSON is still read as JSON.
    let json_path = dir.join("json_inside.glb");
    std::fs::write(&json_path, r#"{"asset":{"version":"2.0"}}"#).unwrap();
    assert!(load_gltf(json_path.to_str().unwrap()).is_ok());
    std::fs::remove_dir_all(&dir).ok();
}

/// Generated bad documents (written to a temporary folder) for cases that need no binary data.
#[test]
fn generated_bad_documents_fail_cleanly() {
    let dir = std::env::temp_dir().join(format!("pathsweep-gltf-errors-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cases: &[(&str, &str, &str)] = &[
        ("", "", "invalid JSON"),
        ("[]", "", "not a JSON object"),
        ("{}", "", "missing field `asset`"),
        (r#"{"asset":{"version":"1.0"}}"#, "asset.version", "not supported"),
        (r#"{"asset":{"version":"2.0"},"nodes":[{"mesh":3}]}"#, "nodes[0].mesh", "does not exist"),
        (r#"{"asset":{"version":"2.0"},"scene":2,"scenes":[]}"#, "scene", "does not exist"),
        (r#"{"asset":{"version":"2.0"},"nodes":[{"translation":[0,0,1e39]}]}"#, "nodes[0]", "not finite"),
        (r#"{"asset":{"version":"2.0"},"nodes":[{"rotation":[0,0,0,0]}]}"#, "nodes[0]", "not a unit quaternion"),
        (r#"{"asset":{"version":"2.0"},"nodes":[{"children":[0]}]}"#, "nodes[0].children[0]", "own child"),
        (
            r#"{"asset":{"version":"2.0"},"nodes":[{"camera":0}],"cameras":[{"type":"perspective","perspective":{"yfov":0,"znear":0.1}}]}"#,
            "cameras[0]",
            "yfov",
        ),
        (
            r#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":4,"uri":"data:application/octet-stream;base64,@@@@"}]}"#,
            "buffers[0]",
            "invalid base64",
        ),
        (r#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":4,"uri":"https://example.com/a.bin"}]}"#, "buffers[0]", "only data: URIs"),
        (r#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":4}]}"#, "buffers[0]", "no uri"),
        (
            r#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":4,"uri":"data:application/gltf-buffer;base64,AAAAAA=="}],"bufferViews":[{"buffer":0,"byteLength":4}],"accessors":[{"bufferView":0,"componentType":5126,"count":1,"type":"VEC3","min":[0,0,0],"max":[0,0,0]}],"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],"nodes":[{"mesh":0}]}"#,
            "accessors[0]",
            "runs past the end of bufferViews[0]",
        ),
        (
            r#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":4,"uri":"data:application/gltf-buffer;base64,AAAAAA=="}],"bufferViews":[{"buffer":0,"byteLength":4,"byteStride":4}],"accessors":[{"bufferView":0,"componentType":5126,"count":1,"type":"VEC3","min":[0,0,0],"max":[0,0,0]}],"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],"nodes":[{"mesh":0}]}"#,
            "accessors[0]",
            "smaller than the element size",
        ),
        (
            r#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":12,"uri":"data:application/gltf-buffer;base64,AAAAAAAAAAAAAAAA"}],"bufferViews":[{"buffer":0,"byteLength":12}],"accessors":[{"bufferView":0,"componentType":5126,"count":1,"type":"VEC3","min":[0,0,0],"max":[0,0,0]},{"bufferView":0,"componentType":5126,"count":3,"type":"SCALAR"}],"meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],"nodes":[{"mesh":0}]}"#,
            "accessors[1]",
            "indices must be unsigned integers",
        ),
        (
            r#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":12,"uri":"data:application/gltf-buffer;base64,AAAAAAAAAAAAAAAA"}],"bufferViews":[{"buffer":0,"byteLength":12}],"accessors":[{"bufferView":0,"componentType":5126,"count":1,"type":"VEC3","min":[0,0,0],"max":[0,0,0]}],"nodes":[{}],"animations":[{"samplers":[{"input":0,"output":0}],"channels":[{"sampler":0,"target":{"node":0,"path":"translation"}}]}]}"#,
            "accessors[0]",
            "expected SCALAR",
        ),
        (
            r#"{"asset":{"version":"2.0"},"nodes":[{}],"animations":[{"samplers":[],"channels":[{"sampler":0,"target":{"node":0,"path":"translation"}}]}]}"#,
            "animations[0].channels[0].sampler",
            "does not exist",
        ),
    ];
    for (i, (text, element, part)) in cases.iter().enumerate() {
        let path = dir.join(format!("case{i}.gltf"));
        std::fs::write(&path, text).unwrap();
        let path = path.to_string_lossy().into_owned();
        let r = std::panic::catch_unwind(|| load_gltf(&path)).unwrap_or_else(|_| panic!("case {i} panicked: {text}"));
        let e = r.err().unwrap_or_else(|| panic!("case {i} loaded: {text}"));
        assert_eq!(e.file, path);
        assert_eq!(&e.element, element, "case {i}: {e}");
        assert!(e.message.contains(part), "case {i}: {e}");
        assert!(!e.to_string().contains('\n'), "case {i}: {e}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// Random corruptions of a valid file never panic (errors or successes are both fine).
#[test]
fn corrupted_files_never_panic() {
    let src = std::fs::read(format!("{DATA}/interpolation.gltf")).unwrap();
    let glb = std::fs::read(format!("{DATA}/triangle.glb")).unwrap();
    let dir = std::env::temp_dir().join(format!("pathsweep-gltf-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    for round in 0..300 {
        let (base, ext) = if round % 3 == 0 { (&glb, "glb") } else { (&src, "gltf") };
        let mut bytes = base.clone();
        for _ in 0..1 + next() % 4 {
            let at = (next() % bytes.len() as u64) as usize;
            match next() % 3 {
                0 => bytes[at] = b"0123456789-.e,]}[{\"x"[(next() % 20) as usize],
                1 => bytes[at] = next() as u8,
                _ => bytes.truncate(at.max(1)),
            }
        }
        let path = dir.join(format!("fuzz{round}.{ext}"));
        std::fs::write(&path, &bytes).unwrap();
        let path = path.to_string_lossy().into_owned();
        let r = std::panic::catch_unwind(|| load_gltf(&path));
        assert!(r.is_ok(), "round {round}: the importer panicked");
        if let Ok(Err(e)) = r {
            assert!(!e.to_string().contains('\n'), "round {round}: {e}");
            assert!(!e.message.contains("internal error"), "round {round}: {e}");
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// Numbers in valid documents replaced by out-of-range indices, offsets, counts, component
/// types and non-numbers: never a panic, never an internal error.
#[test]
fn mutated_numbers_never_panic() {
    let names = ["interpolation.gltf", "hierarchy.gltf", "modes.gltf", "lights.gltf", "external.gltf"];
    let docs: Vec<String> = names.iter().map(|n| std::fs::read_to_string(format!("{DATA}/{n}")).unwrap()).collect();
    let dir = std::env::temp_dir().join(format!("pathsweep-gltf-mutate-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for f in ["external.bin", "checker.png"] {
        std::fs::copy(format!("{DATA}/{f}"), dir.join(f)).unwrap();
    }
    let replacements = [
        "0",
        "1",
        "2",
        "3",
        "-1",
        "4294967295",
        "99",
        "1e39",
        "0.5",
        "5120",
        "5122",
        "5123",
        "5125",
        "5126",
        "[]",
        "{}",
        "null",
        "\"x\"",
        "12",
        "65536",
        "true",
    ];
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    for round in 0..1000 {
        let mut text = docs[(next() % docs.len() as u64) as usize].clone();
        for _ in 0..1 + next() % 3 {
            // Starts of number tokens outside strings (base64 payloads are strings).
            let b = text.as_bytes();
            let mut starts = Vec::new();
            let mut in_string = false;
            for i in 0..b.len() {
                if b[i] == b'"' {
                    in_string = !in_string;
                } else if !in_string && b[i].is_ascii_digit() && i > 0 && !(b[i - 1].is_ascii_digit() || b".-eE+".contains(&b[i - 1])) {
                    starts.push(i);
                }
            }
            let at = starts[(next() % starts.len() as u64) as usize];
            let mut end = at;
            while end < b.len() && (b[end].is_ascii_digit() || b".eE-+".contains(&b[end])) {
                end += 1;
            }
            let with = replacements[(next() % replacements.len() as u64) as usize];
            text = format!("{}{}{}", &text[..at], with, &text[end..]);
        }
        let path = dir.join("mutated.gltf");
        std::fs::write(&path, &text).unwrap();
        let path = path.to_string_lossy().into_owned();
        let r = std::panic::catch_unwind(|| load_gltf(&path));
        assert!(r.is_ok(), "round {round}: the importer panicked on\n{text}");
        if let Ok(Err(e)) = r {
            assert!(!e.message.contains("internal error"), "round {round}: {e}\n{text}");
            assert!(!e.to_string().contains('\n'), "round {round}: {e}");
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn nan_in_a_morph_target() {
    // Refused even at weight 0: the file is broken whatever its weights.
    let e = fails("bad_morph_nan.gltf", "meshes[0].primitives[0]", "morph target 0 POSITION (accessors[1]) element 1 has the value NaN");
    assert!(e.message.contains("not finite"), "{e}");
}

#[test]
fn a_joint_index_beyond_the_skin_is_an_error() {
    fails("bad_joint_index.gltf", "meshes[0].primitives[0]", "JOINTS_0 (accessors[3]) element 3 names joint 5, but skins[0] has 2 joints");
}

#[test]
fn a_weights_channel_must_animate_every_morph_target() {
    fails("bad_weight_count.gltf", "animations[0].channels[0]", "animates 3 morph target weights per key, but meshes[0] has 2 morph targets");
}

#[test]
fn animation_pointers_to_nothing_or_out_of_range() {
    fails("bad_pointer_target.gltf", "animations[0].channels[0]", "names cameras[3], which does not exist");
    fails("bad_pointer_yfov.gltf", "animations[0].samplers[0]", "key 1 sets perspective/yfov to 4");
}

#[test]
fn gpu_instances_of_different_counts() {
    fails("bad_instancing_counts.gltf", "nodes[0].extensions.EXT_mesh_gpu_instancing", "SCALE has 3 instances, TRANSLATION has 2");
}

#[test]
fn visibility_that_is_not_a_boolean() {
    fails("bad_visibility.gltf", "nodes[0].extensions.KHR_node_visibility", "visible must be true or false");
}
