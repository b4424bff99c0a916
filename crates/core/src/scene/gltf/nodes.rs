//! The scene's node hierarchy: node transforms, mesh primitives, cameras and punctual lights.
//!
//! Nodes are visited depth first, children in file order, starting from the roots of the
//! chosen scene in the order the scene lists them; "the first camera" is the first one met
//! in that order.

use std::collections::hash_map::Entry;
use std::collections::HashMap;
use std::sync::Arc;

use gltf::json;
use gltf::json::accessor::Type;
use gltf::json::camera::Type as CameraType;
use gltf::json::extensions::scene::khr_lights_punctual::Type as LightType;
use gltf::json::mesh::{Mode, Semantic};
use gltf::json::validation::Checked;

use super::animation::{NodeTracks, WeightKeys};
use super::data::{first_non_finite, read_floats, read_indices, Ctx};
use super::pointers::{track_of, LightTracks, PointedTracks};
use super::skins;
use crate::animation::{KeyedColor, Motion, NodeGraph, NodeId, NodeMotion, Track, Visibility};
use crate::camera::Lens;
use crate::error::SceneResult;
use crate::geometry::accel::Instance;
use crate::geometry::deform::{Deformation, Morph, MorphTarget, Skin, VertexPose};
use crate::geometry::{tangents, TriangleMesh};
use crate::light::punctual::{clamp_cone, LightKeys};
use crate::material::MaterialDesc;
use crate::math::{Affine3A, Mat4, Quat, Rgb, Vec2, Vec3, Vec4};
use crate::scene::{CameraDesc, PunctualKind, PunctualLightDesc};

pub(super) struct Walk {
    pub meshes: Vec<TriangleMesh>,
    pub instances: Vec<Instance>,
    pub cameras: Vec<CameraDesc>,
    pub lights: Vec<PunctualLightDesc>,
    /// Whether some primitive has no material (the default material is appended after the file's).
    pub uses_default_material: bool,
}

/// The root nodes to render: the `scene` property, else scene 0, else every node without a parent.
fn roots(ctx: &Ctx, parent: &[Option<usize>]) -> SceneResult<Vec<usize>> {
    let root = &ctx.root;
    let si = match (root.scene, root.scenes.is_empty()) {
        (Some(s), _) => Some(s.value()),
        (None, false) => Some(0),
        (None, true) => None,
    };
    let Some(si) = si else {
        return Ok((0..root.nodes.len()).filter(|&i| parent[i].is_none()).collect());
    };
    let scene = root.scenes.get(si).ok_or_else(|| ctx.err("scene", format!("scenes[{si}] does not exist")))?;
    let mut out = Vec::with_capacity(scene.nodes.len());
    for (k, n) in scene.nodes.iter().enumerate() {
        let n = n.value();
        if n >= root.nodes.len() {
            return Err(ctx.err(format!("scenes[{si}].nodes[{k}]"), format!("nodes[{n}] does not exist")));
        }
        if let Some(p) = parent[n] {
            return Err(ctx.err(
                format!("scenes[{si}].nodes[{k}]"),
                format!("nodes[{n}] is a child of nodes[{p}], so it cannot be a root of the scene"),
            ));
        }
        if out.contains(&n) {
            return Err(ctx.err(format!("scenes[{si}].nodes[{k}]"), format!("nodes[{n}] is listed twice")));
        }
        out.push(n);
    }
    Ok(out)
}

fn finite3(v: &[f32]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// A node's local transform with the animation tracks that target it.
fn node_motion(ctx: &Ctx, ni: usize, node: &json::Node, tracks: Option<NodeTracks>) -> SceneResult<NodeMotion> {
    let el = format!("nodes[{ni}]");
    let name = node.name.clone().unwrap_or_else(|| format!("node {ni}"));
    let tracks = tracks.unwrap_or_default();
    let animated = tracks.translation.is_some() || tracks.rotation.is_some() || tracks.scale.is_some();
    let mut motion = if let Some(m) = node.matrix {
        if !finite3(&m) {
            return Err(ctx.err(&el, "matrix is not finite"));
        }
        if node.translation.is_some() || node.rotation.is_some() || node.scale.is_some() {
            ctx.warn(&el, "has both a matrix and translation/rotation/scale; the matrix is used");
        }
        if m[3].abs() > 1e-6 || m[7].abs() > 1e-6 || m[11].abs() > 1e-6 || (m[15] - 1.0).abs() > 1e-6 {
            ctx.warn(&el, "matrix is not affine (its last row is not 0 0 0 1); the last row is ignored");
        }
        let aff = Affine3A::from_mat4(Mat4::from_cols_array(&m));
        let nm = NodeMotion::fixed(name, aff);
        if animated {
            let (t, r, s) = nm.rest_trs;
            if !(finite3(&t.to_array()) && finite3(&r.to_array()) && finite3(&s.to_array())) {
                return Err(ctx.err(&el, "is animated, but its matrix cannot be decomposed into translation, rotation and scale"));
            }
            ctx.warn(
                &el,
                "is animated but has a matrix (the spec forbids this); the matrix is decomposed into translation, rotation and scale",
            );
        }
        nm
    } else {
        let t = node.translation.unwrap_or([0.0; 3]);
        let r = node.rotation.map_or([0.0, 0.0, 0.0, 1.0], |q| q.0);
        let s = node.scale.unwrap_or([1.0; 3]);
        if !finite3(&t) {
            return Err(ctx.err(&el, "translation is not finite"));
        }
        if !finite3(&r) {
            return Err(ctx.err(&el, "rotation is not finite"));
        }
        if !finite3(&s) {
            return Err(ctx.err(&el, "scale is not finite"));
        }
        let q = Quat::from_array(r);
        let l = q.length();
        if l.is_nan() || l <= 1e-6 {
            return Err(ctx.err(&el, format!("rotation has length {l}, not a unit quaternion")));
        }
        let q = q / l;
        let (t, s) = (Vec3::from_array(t), Vec3::from_array(s));
        NodeMotion {
            name,
            rest: Affine3A::from_scale_rotation_translation(s, q, t),
            rest_trs: (t, q, s),
            translation: None,
            rotation: None,
            scale: None,
        }
    };
    motion.translation = tracks.translation.map(|t| t.0);
    motion.rotation = tracks.rotation.map(|t| t.0);
    motion.scale = tracks.scale.map(|t| t.0);
    Ok(motion)
}

fn mode_name(m: Mode) -> &'static str {
    match m {
        Mode::Points => "POINTS",
        Mode::Lines => "LINES",
        Mode::LineLoop => "LINE_LOOP",
        Mode::LineStrip => "LINE_STRIP",
        Mode::Triangles => "TRIANGLES",
        Mode::TriangleStrip => "TRIANGLE_STRIP",
        Mode::TriangleFan => "TRIANGLE_FAN",
    }
}

/// Reads an optional per-vertex attribute with `n` elements of one of `types` (as floats, the
/// components of each element in a row).
fn attribute(ctx: &Ctx, el: &str, prim: &json::mesh::Primitive, sem: Semantic, types: &[Type], n: usize) -> SceneResult<Option<Vec<f32>>> {
    let label = sem.to_string();
    let Some(acc) = prim.attributes.get(&Checked::Valid(sem)) else { return Ok(None) };
    vertex_floats(ctx, el, acc.value(), &label, types, n).map(Some)
}

/// Accessor `acc`, `label` of primitive `el`: one element of one of `types` per vertex (`n`
/// of them), every value finite; the components of each element in a row.
pub(super) fn vertex_floats(ctx: &Ctx, el: &str, acc: usize, label: &str, types: &[Type], n: usize) -> SceneResult<Vec<f32>> {
    let d = read_floats(ctx, acc, types, true, &format!("{label} of {el}"))?;
    if d.count != n {
        return Err(ctx.err(el, format!("{label} (accessors[{acc}]) has {} elements, but POSITION has {n}", d.count)));
    }
    if let Some((i, v)) = first_non_finite(&d) {
        return Err(ctx.err(el, format!("{label} (accessors[{acc}]) element {i} has the value {v}, which is not finite")));
    }
    Ok(d.data.iter().map(|&v| v as f32).collect())
}

/// What of material `m`, as loaded, needs tangents: its normal map or its anisotropy (by their
/// glTF names), or nothing.
fn needs_tangents(materials: &[MaterialDesc], m: usize) -> Option<&'static str> {
    let material = materials.get(m)?;
    if material.normal_texture.is_some() {
        Some("normalTexture")
    } else {
        material.has_anisotropy().then_some("KHR_materials_anisotropy")
    }
}

/// The number of morph targets of glTF mesh `mi` (the most any of its primitives has).
fn morph_target_count(ctx: &Ctx, mi: usize) -> usize {
    ctx.root.meshes[mi].primitives.iter().map(|p| p.targets.as_ref().map_or(0, |t| t.len())).max().unwrap_or(0)
}

/// The morph target weights of node `ni`'s mesh `mi`: the node's, else the mesh's, else zeros,
/// one per target of the mesh's primitives (a list of another length is warned about and cut
/// or padded with zeros).
fn morph_weights(ctx: &Ctx, ni: usize, mi: usize) -> Vec<f32> {
    let mesh = &ctx.root.meshes[mi];
    let targets = morph_target_count(ctx, mi);
    let node = &ctx.root.nodes[ni];
    let (given, el) = match (&node.weights, &mesh.weights) {
        (Some(w), _) => (w, format!("nodes[{ni}]")),
        (None, Some(w)) => (w, format!("meshes[{mi}]")),
        (None, None) => return vec![0.0; targets],
    };
    if given.len() != targets {
        ctx.warn(&el, format!("has {} morph target weights, but meshes[{mi}] has {targets} targets; the missing ones are 0, extra ones ignored", given.len()));
    }
    let mut weights: Vec<f32> = given.iter().copied().take(targets).collect();
    weights.resize(targets, 0.0);
    for w in &mut weights {
        if !w.is_finite() {
            ctx.warn(&el, format!("morph target weight {w} is not finite; using 0"));
            *w = 0.0;
        }
    }
    weights
}

/// The displacements of each morph target of `prim`, which has `n` vertices. Every target is
/// read, whatever its weight: a broken target is an error.
fn read_morph_targets(ctx: &Ctx, el: &str, prim: &json::mesh::Primitive, n: usize) -> SceneResult<Vec<MorphTarget>> {
    let displacement = |acc: Option<json::Index<json::Accessor>>, what: &str| -> SceneResult<Option<Vec<Vec3>>> {
        let Some(acc) = acc else { return Ok(None) };
        let d = vertex_floats(ctx, el, acc.value(), what, &[Type::Vec3], n)?;
        Ok(Some(d.chunks_exact(3).map(|c| Vec3::new(c[0], c[1], c[2])).collect()))
    };
    let mut targets = Vec::new();
    for (k, target) in prim.targets.iter().flatten().enumerate() {
        targets.push(MorphTarget {
            positions: displacement(target.positions, &format!("morph target {k} POSITION"))?,
            normals: displacement(target.normals, &format!("morph target {k} NORMAL"))?,
            tangents: displacement(target.tangents, &format!("morph target {k} TANGENT"))?,
        });
    }
    Ok(targets)
}

/// Adds `weights` times the displacements of each morph target to the positions, normals and
/// tangents (spec 3.7.2.2), renormalising the directions.
fn apply_morph_targets(targets: &[MorphTarget], weights: &[f32], vertices: &mut VertexPose) {
    // Directions are renormalised only where a target moved them: the rest stay bit for bit as
    // read.
    let (mut normals_moved, mut tangents_moved) = (false, false);
    for (k, target) in targets.iter().enumerate() {
        let (n, t) = vertices.add_target(target, weights.get(k).copied().unwrap_or(0.0));
        normals_moved |= n;
        tangents_moved |= t;
    }
    vertices.renormalise(normals_moved, tangents_moved);
}

/// One glTF primitive as a triangle mesh, its morph targets applied with `weights`, with the
/// targets' displacements (for animated weights); None (with a warning) when it has nothing to
/// render.
fn build_primitive(ctx: &Ctx, materials: &[MaterialDesc], mi: usize, pi: usize, weights: &[f32]) -> SceneResult<Option<(TriangleMesh, Vec<MorphTarget>)>> {
    let mesh = &ctx.root.meshes[mi];
    let prim = &mesh.primitives[pi];
    let el = format!("meshes[{mi}].primitives[{pi}]");
    let mode = match prim.mode {
        Checked::Valid(m) => m,
        Checked::Invalid => return Err(ctx.err(&el, "invalid mode")),
    };
    if matches!(mode, Mode::Points | Mode::Lines | Mode::LineLoop | Mode::LineStrip) {
        ctx.warn(&el, format!("mode {} is not supported (only triangles are rendered); the primitive is skipped", mode_name(mode)));
        return Ok(None);
    }
    let pos = prim.attributes.get(&Checked::Valid(Semantic::Positions)).ok_or_else(|| ctx.err(&el, "has no POSITION attribute"))?.value();
    let d = read_floats(ctx, pos, &[Type::Vec3], true, &format!("POSITION of {el}"))?;
    if let Some((i, v)) = first_non_finite(&d) {
        return Err(ctx.err(&el, format!("POSITION (accessors[{pos}]) vertex {i} has the value {v}, which is not finite")));
    }
    let n = d.count;
    let positions: Vec<Vec3> = d.data.chunks_exact(3).map(|c| Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32)).collect();
    let normals = attribute(ctx, &el, prim, Semantic::Normals, &[Type::Vec3], n)?
        .map(|v| v.chunks_exact(3).map(|c| Vec3::new(c[0], c[1], c[2]).normalize_or_zero()).collect::<Vec<_>>());
    let uv_set = |set| -> SceneResult<Option<Vec<Vec2>>> {
        Ok(attribute(ctx, &el, prim, Semantic::TexCoords(set), &[Type::Vec2], n)?.map(|v| v.chunks_exact(2).map(|c| Vec2::new(c[0], c[1])).collect()))
    };
    let (uvs, uvs1) = (uv_set(0)?, uv_set(1)?);
    let tangents = attribute(ctx, &el, prim, Semantic::Tangents, &[Type::Vec4], n)?
        .map(|v| v.chunks_exact(4).map(|c| Vec4::new(c[0], c[1], c[2], c[3])).collect::<Vec<_>>());
    // RGB or RGBA; alpha (coverage) is not rendered.
    let colors = attribute(ctx, &el, prim, Semantic::Colors(0), &[Type::Vec3, Type::Vec4], n)?.map(|v| {
        let width = v.len() / n.max(1);
        v.chunks_exact(width.max(1)).map(|c| Vec3::new(c[0], c[1], c[2])).collect::<Vec<_>>()
    });

    let indices: Vec<u32> = match prim.indices {
        Some(ia) => {
            let ia = ia.value();
            let idx = read_indices(ctx, ia, &format!("indices of {el}"))?;
            if let Some(k) = idx.iter().position(|&v| v as usize >= n) {
                return Err(ctx.err(
                    &el,
                    format!("index {} at position {k} of accessors[{ia}] is out of range: the primitive has {n} vertices", idx[k]),
                ));
            }
            idx
        }
        None => (0..n as u32).collect(),
    };
    let m = indices.len();
    let mut tris: Vec<[u32; 3]> = Vec::with_capacity(m / 3 + 1);
    match mode {
        Mode::Triangles => {
            if !m.is_multiple_of(3) {
                ctx.warn(&el, format!("has {m} indices, not a multiple of 3; the last {} are ignored", m % 3));
            }
            tris.extend(indices.chunks_exact(3).map(|c| [c[0], c[1], c[2]]));
        }
        Mode::TriangleStrip => {
            for i in 0..m.saturating_sub(2) {
                // Spec 3.7.2.1: p_i = {v_i, v_{i+(1+i%2)}, v_{i+(2-i%2)}}.
                tris.push([indices[i], indices[i + 1 + i % 2], indices[i + 2 - i % 2]]);
            }
        }
        Mode::TriangleFan => {
            for i in 0..m.saturating_sub(2) {
                tris.push([indices[i + 1], indices[i + 2], indices[0]]);
            }
        }
        _ => unreachable!("line and point modes return above"),
    }
    // Triangles that repeat a vertex have no area (strips use them as restarts).
    tris.retain(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2]);
    if tris.is_empty() {
        ctx.warn(&el, "has no triangles; the primitive is skipped");
        return Ok(None);
    }
    let base = mesh.name.clone().unwrap_or_else(|| format!("mesh {mi}"));
    let name = if mesh.primitives.len() > 1 { format!("{base}[{pi}]") } else { base };
    let mut vertices = VertexPose { positions, normals, tangents };
    let targets = read_morph_targets(ctx, &el, prim, n)?;
    apply_morph_targets(&targets, weights, &mut vertices);
    let mut tm = TriangleMesh::new(name, vertices.positions, tris);
    tm.normals = vertices.normals;
    tm.uvs = uvs;
    tm.uvs1 = uvs1;
    tm.tangents = vertices.tangents;
    tm.colors = colors;
    let needing = prim.material.map(|m| m.value()).and_then(|m| Some((m, needs_tangents(materials, m)?)));
    if let (None, Some((m, what))) = (&tm.tangents, needing) {
        tm.tangents = tangents::generate(&tm);
        if tm.tangents.is_none() {
            let consequence = if what == "normalTexture" { "the normal map is not applied here" } else { "the anisotropy's direction is arbitrary here" };
            ctx.warn(&el, format!("has no TEXCOORD_0, which the {what} of materials[{m}] needs; {consequence}"));
        }
    }
    Ok(Some((tm, targets)))
}

/// Walks the chosen scene and collects what it places.
pub(super) fn walk(ctx: &Ctx, mut tracks: HashMap<usize, NodeTracks>, pointed: &PointedTracks, materials: &[MaterialDesc]) -> SceneResult<Walk> {
    let root = &ctx.root;
    let n = root.nodes.len();
    let mut parent: Vec<Option<usize>> = vec![None; n];
    for (i, node) in root.nodes.iter().enumerate() {
        for (k, c) in node.children.iter().flatten().enumerate() {
            let c = c.value();
            let el = format!("nodes[{i}].children[{k}]");
            if c >= n {
                return Err(ctx.err(el, format!("nodes[{c}] does not exist")));
            }
            if c == i {
                return Err(ctx.err(el, "a node cannot be its own child"));
            }
            if let Some(p) = parent[c] {
                return Err(ctx.err(el, format!("nodes[{c}] is already a child of nodes[{p}] (the node hierarchy must be a tree)")));
            }
            parent[c] = Some(i);
        }
    }
    let roots = roots(ctx, &parent)?;

    let mut out = Walk { meshes: Vec::new(), instances: Vec::new(), cameras: Vec::new(), lights: Vec::new(), uses_default_material: false };
    let mut graph = NodeGraph::default();
    let mut visited = vec![false; n];
    let mut mesh_of: HashMap<(usize, usize, Vec<u32>), Option<usize>> = HashMap::new();
    // The morph targets of each mesh in `out.meshes`, for the instances whose weights move.
    let mut mesh_targets: Vec<Vec<MorphTarget>> = Vec::new();
    let mut node_ids: Vec<Option<NodeId>> = vec![None; n];
    let mut moving: Vec<Deforming> = Vec::new();
    let lights = ctx.punctual_lights();

    // Each entry carries when its parent is visible (KHR_node_visibility hides a subtree).
    let mut stack: Vec<(usize, Option<NodeId>, Visibility)> = roots.iter().rev().map(|&r| (r, None, Visibility::constant(true))).collect();
    while let Some((ni, parent_id, parent_visibility)) = stack.pop() {
        let el = format!("nodes[{ni}]");
        if std::mem::replace(&mut visited[ni], true) {
            return Err(ctx.err(&el, "is reached twice while walking the scene (the node hierarchy has a cycle)"));
        }
        let node = &root.nodes[ni];
        let mut node_tracks = tracks.remove(&ni);
        let weight_keys = node_tracks.as_mut().and_then(|t| t.weights.take());
        let motion = node_motion(ctx, ni, node, node_tracks)?;
        let id = graph.add(motion, parent_id);
        node_ids[ni] = Some(id);
        let node_name = node.name.clone();
        if let (None, Some((_, cel))) = (node.mesh, &weight_keys) {
            ctx.warn(cel, format!("animates the morph target weights of nodes[{ni}], which has no mesh; ignored"));
        }

        let own = match pointed.visibility.get(&ni) {
            Some((keys, _)) => keys.clone(),
            None => Visibility::constant(node_visible(ctx, ni)?),
        };
        let visibility = parent_visibility.and(&own);
        // Shown at some time; and when, if not always.
        let visible = visibility.fixed() != Some(false);
        let comes_and_goes = visibility.fixed().is_none().then_some(&visibility);
        if let Some(mi) = node.mesh.filter(|_| visible) {
            let mi = mi.value();
            let mesh = root.meshes.get(mi).ok_or_else(|| ctx.err(&el, format!("meshes[{mi}] does not exist")))?;
            let skin = node.skin.map(|s| s.value());
            let name = node_name.clone().unwrap_or_else(|| format!("node {ni}"));
            let instances = gpu_instances(ctx, ni, &mut graph, id, skin.is_some())?;
            let instanced = instances.is_some();
            let (placements, total): (Vec<(Motion, String)>, usize) = match instances {
                None => (vec![(Motion::from_graph(&graph, id), name)], 1),
                Some((children, total)) => {
                    let named = children.iter().map(|&(c, k)| (Motion::from_graph(&graph, c), format!("{name} (instance {k})")));
                    (named.collect(), total)
                }
            };
            // Instances left out for a zero scale of their own, then those whose world transform is.
            let mut singular = total - placements.len();
            let weight_tracks = match weight_keys {
                Some((keys, cel)) => animated_weights(ctx, &cel, mi, keys)?,
                None => None,
            };
            // Nodes that give a mesh other morph weights get their own copy of it; animated
            // weights start from the base mesh.
            let weights = match &weight_tracks {
                Some(tracks) => vec![0.0; tracks.len()],
                None => morph_weights(ctx, ni, mi),
            };
            let weight_bits: Vec<u32> = weights.iter().map(|w| w.to_bits()).collect();
            for (motion, instance_name) in &placements {
                // A skinned mesh ignores its node's transform (the joints place it).
                let zero_scale = skin.is_none() && !motion.is_animated() && {
                    let det = motion.at(0.0).matrix3.determinant();
                    !(det != 0.0 && det.is_finite())
                };
                if zero_scale {
                    singular += 1;
                    continue;
                }
                for pi in 0..mesh.primitives.len() {
                    let key = (mi, pi, weight_bits.clone());
                    let mesh_index = match mesh_of.get(&key) {
                        Some(&m) => m,
                        None => {
                            let m = build_primitive(ctx, materials, mi, pi, &weights)?.map(|(tm, targets)| {
                                out.meshes.push(tm);
                                mesh_targets.push(targets);
                                out.meshes.len() - 1
                            });
                            mesh_of.insert(key, m);
                            m
                        }
                    };
                    let Some(mesh_index) = mesh_index else { continue };
                    let material = match mesh.primitives[pi].material {
                        Some(m) => m.value(),
                        None => {
                            out.uses_default_material = true;
                            materials.len()
                        }
                    };
                    if skin.is_some() || weight_tracks.is_some() {
                        moving.push(Deforming { instance: out.instances.len(), node: ni, mi, pi, skin, weights: weight_tracks.clone() });
                    }
                    let mut instance = Instance::new(instance_name.clone(), mesh_index, material, motion.clone());
                    instance.visibility = comes_and_goes.cloned();
                    out.instances.push(instance);
                }
            }
            match (singular, instanced) {
                (0, _) => {}
                (_, false) => ctx.warn(&el, "its world transform is singular (a zero scale); its mesh is not rendered"),
                (k, true) => ctx.warn(
                    &el,
                    format!("{k} of its {total} EXT_mesh_gpu_instancing instances have a singular world transform (a zero scale); they are not rendered"),
                ),
            }
        }

        if let Some(ci) = node.camera {
            let ci = ci.value();
            let cel = format!("cameras[{ci}]");
            let cam = root.cameras.get(ci).ok_or_else(|| ctx.err(&el, format!("{cel} does not exist")))?;
            let (lens, aspect) = match (&cam.type_, &cam.perspective, &cam.orthographic) {
                (Checked::Valid(CameraType::Perspective), Some(p), _) => {
                    if !(p.yfov > 0.0 && p.yfov < std::f32::consts::PI) {
                        return Err(ctx.err(&cel, format!("yfov {} must be between 0 and pi radians", p.yfov)));
                    }
                    let aspect = match p.aspect_ratio {
                        Some(a) if a > 0.0 && a.is_finite() => Some(a),
                        Some(a) => {
                            ctx.warn(&cel, format!("aspectRatio {a} is not positive; ignored"));
                            None
                        }
                        None => None,
                    };
                    (Lens::Perspective { yfov: p.yfov }, aspect)
                }
                (Checked::Valid(CameraType::Perspective), None, _) => {
                    return Err(ctx.err(&cel, "type is perspective, but the perspective property is missing"))
                }
                (Checked::Valid(CameraType::Orthographic), _, Some(o)) => {
                    let magnification = |what: &str, v: f32| {
                        if !(v.is_finite() && v != 0.0) {
                            return Err(ctx.err(&cel, format!("orthographic {what} {v} must be a finite number other than zero")));
                        }
                        if v < 0.0 {
                            ctx.warn(&cel, format!("orthographic {what} {v} is negative; using {}", -v));
                        }
                        Ok(v.abs())
                    };
                    let (xmag, ymag) = (magnification("xmag", o.xmag)?, magnification("ymag", o.ymag)?);
                    (Lens::Orthographic { ymag }, Some(xmag / ymag))
                }
                (Checked::Valid(CameraType::Orthographic), _, None) => {
                    return Err(ctx.err(&cel, "type is orthographic, but the orthographic property is missing"))
                }
                (Checked::Invalid, _, _) => return Err(ctx.err(&cel, "invalid type")),
            };
            let mut name = cam.name.clone().or_else(|| node_name.clone()).unwrap_or_else(|| format!("camera {ci}"));
            if out.cameras.iter().any(|c| c.name == name) {
                name = format!("{name} (nodes[{ni}])");
            }
            let lens_keys = pointed.cameras.get(&ci).and_then(track_of);
            out.cameras.push(CameraDesc { name, lens, aspect, motion: Motion::from_graph(&graph, id), lens_keys });
        }

        if let Some(l) = node.extensions.as_ref().and_then(|e| e.khr_lights_punctual.as_ref()).filter(|_| visible) {
            let li = l.light.value();
            let lel = format!("extensions.KHR_lights_punctual.lights[{li}]");
            let light = lights.get(li).ok_or_else(|| ctx.err(&el, format!("{lel} does not exist")))?;
            let kind = match (&light.type_, &light.spot) {
                (Checked::Valid(LightType::Directional), _) => PunctualKind::Directional,
                (Checked::Valid(LightType::Point), _) => PunctualKind::Point,
                (Checked::Valid(LightType::Spot), spot) => {
                    let (inner, outer) =
                        spot.as_ref().map_or((0.0, std::f32::consts::FRAC_PI_4), |s| (s.inner_cone_angle, s.outer_cone_angle));
                    if !(inner.is_finite() && outer.is_finite()) {
                        return Err(ctx.err(&lel, "spot cone angles are not finite"));
                    }
                    let (i, o) = clamp_cone(inner, outer);
                    if o != outer || i != inner || inner >= outer {
                        ctx.warn(&lel, format!("spot cone angles must satisfy 0 <= innerConeAngle ({inner}) < outerConeAngle ({outer}) <= pi/2; using {i} and {o}"));
                    }
                    PunctualKind::Spot { inner_cone: i, outer_cone: o }
                }
                (Checked::Invalid, _) => return Err(ctx.err(&lel, "invalid type")),
            };
            if !finite3(&light.color) || light.color.iter().any(|&c| c < 0.0) {
                return Err(ctx.err(&lel, "color must be finite and non-negative"));
            }
            if !(light.intensity.is_finite() && light.intensity >= 0.0) {
                return Err(ctx.err(&lel, format!("intensity {} must be finite and non-negative", light.intensity)));
            }
            if light.range.is_some() {
                ctx.warn(&lel, "range is ignored (physically based inverse-square falloff)");
            }
            let name = light.name.clone().or_else(|| node_name.clone()).unwrap_or_else(|| format!("light {li}"));
            let keys = match (pointed.lights.get(&li), comes_and_goes) {
                (None, None) => None,
                (tracks, shown) => Some(light_keys(light, &kind, &tracks.cloned().unwrap_or_default(), shown)),
            };
            out.lights.push(PunctualLightDesc {
                name,
                kind,
                intensity: Rgb::from_array(light.color) * light.intensity,
                motion: Motion::from_graph(&graph, id),
                keys,
            });
        }

        for c in node.children.iter().flatten().rev() {
            stack.push((c.value(), Some(id), visibility.clone()));
        }
    }
    attach_deformations(ctx, &mut out, &moving, &mesh_targets, &graph, &node_ids)?;
    Ok(out)
}

/// KHR_node_visibility's static `visible` on node `ni` (true without the extension). A hidden
/// node hides its meshes and lights and those of all its descendants; cameras are not affected.
fn node_visible(ctx: &Ctx, ni: usize) -> SceneResult<bool> {
    let Some(ext) = ctx.raw_extension("nodes", ni, "KHR_node_visibility") else {
        return Ok(true);
    };
    match ext.get("visible") {
        None => Ok(true),
        Some(v) => v.as_bool().ok_or_else(|| ctx.err(format!("nodes[{ni}].extensions.KHR_node_visibility"), "visible must be true or false")),
    }
}

const GPU_INSTANCING: &str = "EXT_mesh_gpu_instancing";

/// The instances of a node (their nodes in the graph with their index in the file) and the
/// file's number of instances.
type GpuInstances = (Vec<(NodeId, usize)>, usize);

/// EXT_mesh_gpu_instancing: the node's mesh is drawn once per instance, each placed by the
/// node's world transform times the instance's own TRANSLATION, ROTATION and SCALE (each
/// optional, all of one count). Returns one child of node `id` per instance with the instance's
/// index (instances with a zero scale are left out) and the file's number of instances, or None
/// when the node has no such extension. On a skinned node, whose joints place the mesh, the instances
/// would all coincide: they are ignored with a warning.
fn gpu_instances(ctx: &Ctx, ni: usize, graph: &mut NodeGraph, id: NodeId, skinned: bool) -> SceneResult<Option<GpuInstances>> {
    let Some(ext) = ctx.raw_extension("nodes", ni, GPU_INSTANCING) else {
        return Ok(None);
    };
    let el = format!("nodes[{ni}].extensions.{GPU_INSTANCING}");
    if skinned {
        ctx.warn(&el, "is ignored on a skinned node (its joints place the mesh); the mesh is rendered once");
        return Ok(None);
    }
    let attributes = ext.get("attributes").and_then(|a| a.as_object()).ok_or_else(|| ctx.err(&el, "attributes is missing or not an object"))?;
    let read = |name: &str, ty: Type, comps: usize| -> SceneResult<Option<Vec<f32>>> {
        let Some(acc) = attributes.get(name) else { return Ok(None) };
        let acc = acc.as_u64().ok_or_else(|| ctx.err(&el, format!("attributes.{name} is not an accessor index")))? as usize;
        // Rotations may be normalized integers, as animation outputs may.
        let d = read_floats(ctx, acc, &[ty], name == "ROTATION", &format!("{name} of {el}"))?;
        if let Some((i, v)) = first_non_finite(&d) {
            return Err(ctx.err(&el, format!("{name} (accessors[{acc}]) instance {i} has value {v}, which is not finite")));
        }
        debug_assert_eq!(d.comps(), comps);
        Ok(Some(d.data.iter().map(|&v| v as f32).collect()))
    };
    let translation = read("TRANSLATION", Type::Vec3, 3)?;
    let rotation = read("ROTATION", Type::Vec4, 4)?;
    let scale = read("SCALE", Type::Vec3, 3)?;
    let counts: Vec<(&str, usize)> = [("TRANSLATION", &translation, 3), ("ROTATION", &rotation, 4), ("SCALE", &scale, 3)]
        .into_iter()
        .filter_map(|(name, v, c)| v.as_ref().map(|v| (name, v.len() / c)))
        .collect();
    let Some(&(_, count)) = counts.first() else {
        return Err(ctx.err(&el, "has none of the attributes TRANSLATION, ROTATION and SCALE"));
    };
    if let Some((name, n)) = counts.iter().find(|(_, n)| *n != count) {
        return Err(ctx.err(&el, format!("{name} has {n} instances, {} has {count}: all attributes must have one count", counts[0].0)));
    }
    let mut children = Vec::with_capacity(count);
    for k in 0..count {
        let t = translation.as_ref().map_or(Vec3::ZERO, |v| Vec3::from_slice(&v[3 * k..3 * k + 3]));
        let s = scale.as_ref().map_or(Vec3::ONE, |v| Vec3::from_slice(&v[3 * k..3 * k + 3]));
        let r = match &rotation {
            None => Quat::IDENTITY,
            Some(v) => {
                let q = Quat::from_slice(&v[4 * k..4 * k + 4]);
                let l = q.length();
                if !(l > 1e-6 && l.is_finite()) {
                    return Err(ctx.err(&el, format!("ROTATION of instance {k} has length {l}, not a unit quaternion")));
                }
                q / l
            }
        };
        if s.x * s.y * s.z != 0.0 {
            children.push((graph.add(NodeMotion::fixed(format!("instance {k}"), Affine3A::from_scale_rotation_translation(s, r, t)), Some(id)), k));
        }
    }
    Ok(Some((children, count)))
}

/// A light's animated parameters: the pointer channels' tracks, the file's static values for
/// the rest (the spot cone as already clamped), and `shown` when its node comes and goes.
fn light_keys(light: &json::extensions::scene::khr_lights_punctual::Light, kind: &PunctualKind, tracks: &LightTracks, shown: Option<&Visibility>) -> Box<LightKeys> {
    let cone = match kind {
        PunctualKind::Spot { inner_cone, outer_cone } => (*inner_cone, *outer_cone),
        _ => (0.0, std::f32::consts::FRAC_PI_4),
    };
    Box::new(LightKeys {
        intensity: KeyedColor {
            color: Rgb::from_array(light.color),
            scale: light.intensity,
            color_keys: track_of(&tracks.color),
            scale_keys: track_of(&tracks.intensity),
            shown: shown.cloned(),
        },
        cone,
        inner_cone_keys: track_of(&tracks.inner_cone),
        outer_cone_keys: track_of(&tracks.outer_cone),
    })
}

/// An instance whose vertices move: skinned by `skin`, or with animated morph weights.
struct Deforming {
    instance: usize,
    node: usize,
    mi: usize,
    pi: usize,
    skin: Option<usize>,
    weights: Option<Vec<Track<f32>>>,
}

/// The tracks of a `weights` channel on a node with mesh `mi`: one per morph target, which must
/// be as many as the mesh has; `None` (with a warning) when the mesh has none.
fn animated_weights(ctx: &Ctx, channel: &str, mi: usize, keys: WeightKeys) -> SceneResult<Option<Vec<Track<f32>>>> {
    let targets = morph_target_count(ctx, mi);
    if targets == 0 {
        ctx.warn(channel, format!("animates morph target weights, but meshes[{mi}] has no morph targets; ignored"));
        return Ok(None);
    }
    if keys.targets() != targets {
        return Err(ctx.err(channel, format!("animates {} morph target weights per key, but meshes[{mi}] has {targets} morph targets", keys.targets())));
    }
    Ok(Some(keys.tracks()))
}

/// Gives each deforming instance its `Deformation`, once the walk has placed every node a skin
/// may name as a joint. A skinned instance is placed by its joints alone (spec 3.7.3: the mesh
/// node's own transform is ignored). A skin whose joints are not all in the scene, or a
/// primitive without joint weights, is rendered unskinned with a warning.
fn attach_deformations(
    ctx: &Ctx,
    out: &mut Walk,
    moving: &[Deforming],
    mesh_targets: &[Vec<MorphTarget>],
    graph: &NodeGraph,
    node_ids: &[Option<NodeId>],
) -> SceneResult<()> {
    let mut skins: HashMap<usize, Option<skins::SkinJoints>> = HashMap::new();
    for d in moving {
        let mesh = out.instances[d.instance].mesh;
        let morph = d.weights.clone().map(|weights| Morph { targets: mesh_targets[mesh].clone(), weights });
        let skin = match d.skin {
            None => None,
            Some(s) => {
                let joints = match skins.entry(s) {
                    Entry::Occupied(e) => e.into_mut(),
                    Entry::Vacant(e) => e.insert(skins::load_skin(ctx, s, graph, node_ids)?),
                };
                let el = format!("meshes[{}].primitives[{}]", d.mi, d.pi);
                let prim = &ctx.root.meshes[d.mi].primitives[d.pi];
                match joints {
                    None => None,
                    Some(skins::SkinJoints { joints, inverse_bind }) => {
                        let vertices = out.meshes[mesh].positions.len();
                        match skins::read_influences(ctx, &el, prim, vertices, s, joints.len())? {
                            Some((influences, starts)) => Some(Skin { joints: joints.clone(), inverse_bind: inverse_bind.clone(), influences, starts }),
                            None => {
                                ctx.warn(&el, format!("is skinned by skins[{s}] (nodes[{}]) but has no JOINTS_0; rendered unskinned", d.node));
                                None
                            }
                        }
                    }
                }
            }
        };
        let instance = &mut out.instances[d.instance];
        if skin.is_some() {
            instance.motion = Motion::fixed(Affine3A::IDENTITY);
        }
        if morph.is_some() || skin.is_some() {
            instance.deformation = Some(Arc::new(Deformation::new(morph, skin)));
        }
    }
    Ok(())
}
