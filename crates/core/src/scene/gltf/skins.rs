//! Skins: a skin's joints and inverse bind matrices, and each vertex's joints and weights
//! (JOINTS_n / WEIGHTS_n), which `geometry::deform::Skin` blends.

use gltf::json;
use gltf::json::accessor::{ComponentType, Type};
use gltf::json::mesh::Semantic;
use gltf::json::validation::Checked;

use super::data::{decode, first_non_finite, read_floats, Ctx};
use super::nodes::vertex_floats;
use crate::animation::{Motion, NodeGraph, NodeId};
use crate::error::SceneResult;
use crate::math::{Affine3A, Mat4};

/// A skin's joints, as motions in the walked scene, and their inverse bind matrices.
pub(super) struct SkinJoints {
    pub joints: Vec<Motion>,
    pub inverse_bind: Vec<Affine3A>,
}

/// Each vertex's (joint, weight) pairs, and where each vertex's pairs begin
/// (`geometry::deform::Skin`).
pub(super) type Influences = (Vec<(u32, f32)>, Vec<u32>);

/// Skin `s`: joints that exist, and one finite inverse bind matrix per joint (the identity
/// without the accessor, as the spec says; a singular one is warned about). `None`, with a warning, when a joint is not in the
/// scene the walk placed (`node_ids` maps the file's nodes to `graph`'s).
pub(super) fn load_skin(ctx: &Ctx, s: usize, graph: &NodeGraph, node_ids: &[Option<NodeId>]) -> SceneResult<Option<SkinJoints>> {
    let el = format!("skins[{s}]");
    let skin = ctx.root.skins.get(s).ok_or_else(|| ctx.err(&el, "does not exist"))?;
    let mut joints = Vec::with_capacity(skin.joints.len());
    for (k, j) in skin.joints.iter().enumerate() {
        let j = j.value();
        if j >= ctx.root.nodes.len() {
            return Err(ctx.err(format!("{el}.joints[{k}]"), format!("nodes[{j}] does not exist")));
        }
        joints.push(j);
    }
    if joints.is_empty() {
        return Err(ctx.err(&el, "has no joints"));
    }
    let inverse_bind = match skin.inverse_bind_matrices {
        None => vec![Affine3A::IDENTITY; joints.len()],
        Some(acc) => {
            let acc = acc.value();
            let d = read_floats(ctx, acc, &[Type::Mat4], false, &format!("inverseBindMatrices of {el}"))?;
            if d.count < joints.len() {
                return Err(ctx.err(&el, format!("inverseBindMatrices (accessors[{acc}]) has {} matrices for {} joints", d.count, joints.len())));
            }
            if let Some((i, v)) = first_non_finite(&d) {
                return Err(ctx.err(&el, format!("inverseBindMatrices (accessors[{acc}]) matrix {i} has the value {v}, which is not finite")));
            }
            let matrices: Vec<Affine3A> = d
                .data
                .chunks_exact(16)
                .take(joints.len())
                .map(|c| {
                    let m: Vec<f32> = c.iter().map(|&v| v as f32).collect();
                    Affine3A::from_mat4(Mat4::from_cols_slice(&m))
                })
                .collect();
            if let Some(i) = matrices.iter().position(|m| m.matrix3.determinant() == 0.0) {
                ctx.warn(&el, format!("inverseBindMatrices (accessors[{acc}]) matrix {i} is singular; what joint {i} carries collapses"));
            }
            matrices
        }
    };
    if let Some(&missing) = joints.iter().find(|&&j| node_ids[j].is_none()) {
        ctx.warn(&el, format!("joint nodes[{missing}] is not in the scene; meshes it skins are rendered unskinned"));
        return Ok(None);
    }
    let joints = joints.iter().filter_map(|&j| node_ids[j]).map(|id| Motion::from_graph(graph, id)).collect();
    Ok(Some(SkinJoints { joints, inverse_bind }))
}

/// Each vertex's (joint, weight) pairs, in the layout of `geometry::deform::Skin` (pairs and
/// per-vertex starts), from every JOINTS_n / WEIGHTS_n set of the primitive; `None` when it has
/// no JOINTS_0. Zero weights are dropped and the rest normalised to sum 1 (a warning when some
/// vertex's sum is off by more than 1 %); a vertex whose weights are all zero keeps its
/// bind-space position (with a warning).
pub(super) fn read_influences(
    ctx: &Ctx,
    el: &str,
    prim: &json::mesh::Primitive,
    n: usize,
    skin: usize,
    joint_count: usize,
) -> SceneResult<Option<Influences>> {
    let mut per_vertex: Vec<Vec<(u32, f32)>> = vec![Vec::new(); n];
    let mut set = 0;
    while let Some(joints_acc) = prim.attributes.get(&Checked::Valid(Semantic::Joints(set))) {
        let joints_acc = joints_acc.value();
        let weights_acc = prim
            .attributes
            .get(&Checked::Valid(Semantic::Weights(set)))
            .ok_or_else(|| ctx.err(el, format!("has JOINTS_{set} but no WEIGHTS_{set}")))?
            .value();
        let joints = decode(ctx, joints_acc, &[Type::Vec4], &format!("JOINTS_{set} of {el}"))?;
        if !matches!(joints.ct, ComponentType::U8 | ComponentType::U16) || joints.normalized {
            return Err(ctx.err(el, format!("JOINTS_{set} (accessors[{joints_acc}]) must be unsigned bytes or shorts, not normalized")));
        }
        if joints.count != n {
            return Err(ctx.err(el, format!("JOINTS_{set} (accessors[{joints_acc}]) has {} elements, but POSITION has {n}", joints.count)));
        }
        let weights = vertex_floats(ctx, el, weights_acc, &format!("WEIGHTS_{set}"), &[Type::Vec4], n)?;
        for (v, influences) in per_vertex.iter_mut().enumerate() {
            for c in 0..4 {
                let (j, w) = (joints.data[4 * v + c] as usize, weights[4 * v + c]);
                if w < 0.0 {
                    return Err(ctx.err(el, format!("WEIGHTS_{set} (accessors[{weights_acc}]) element {v} has the negative weight {w}")));
                }
                if w == 0.0 {
                    continue;
                }
                if j >= joint_count {
                    return Err(ctx.err(el, format!("JOINTS_{set} (accessors[{joints_acc}]) element {v} names joint {j}, but skins[{skin}] has {joint_count} joints")));
                }
                influences.push((j as u32, w));
            }
        }
        set += 1;
    }
    if set == 0 {
        return Ok(None);
    }
    let (mut unweighted, mut off_sum) = (0usize, None);
    let (mut pairs, mut starts) = (Vec::new(), vec![0u32]);
    for (v, influences) in per_vertex.iter().enumerate() {
        let sum: f32 = influences.iter().map(|&(_, w)| w).sum();
        if sum > 0.0 {
            if (sum - 1.0).abs() > 0.01 && off_sum.is_none() {
                off_sum = Some((v, sum));
            }
            pairs.extend(influences.iter().map(|&(j, w)| (j, w / sum)));
        } else {
            unweighted += 1;
        }
        starts.push(pairs.len() as u32);
    }
    if let Some((v, sum)) = off_sum {
        ctx.warn(el, format!("joint weights do not sum to 1 (vertex {v}: {sum}); they are normalised"));
    }
    if unweighted > 0 {
        ctx.warn(el, format!("{unweighted} vertices have no joint weight; they stay in their bind pose"));
    }
    Ok(Some((pairs, starts)))
}
