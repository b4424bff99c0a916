//! A binned-SAH bounding volume hierarchy over boxes, flattened depth-first.
//!
//! The same structure serves the per-mesh bottom level (triangles in object space) and the
//! top level (instances' swept bounds); leaves call back into the owner to test primitives.

use crate::math::{Aabb, Vec3};

const BINS: usize = 12;
const MAX_LEAF: usize = 4;
const TRAVERSAL_COST: f32 = 1.0;
const INTERSECT_COST: f32 = 1.0;

#[derive(Clone, Copy, Debug)]
pub struct BvhNode {
    pub min: Vec3,
    /// Interior: index of the second child (the first follows the node). Leaf: first primitive.
    pub offset: u32,
    pub max: Vec3,
    /// 0 for an interior node, else the number of primitives in the leaf.
    pub count: u16,
    pub axis: u16,
}

#[derive(Clone, Debug, Default)]
pub struct Bvh {
    pub nodes: Vec<BvhNode>,
    /// Primitive indices in leaf order.
    pub order: Vec<u32>,
}

struct BuildItem {
    bounds: Aabb,
    centroid: Vec3,
    index: u32,
}

impl Bvh {
    pub fn build(boxes: &[Aabb]) -> Bvh {
        let mut items: Vec<BuildItem> =
            boxes.iter().enumerate().map(|(i, b)| BuildItem { bounds: *b, centroid: b.center(), index: i as u32 }).collect();
        let mut bvh = Bvh { nodes: Vec::with_capacity(2 * boxes.len().max(1)), order: Vec::with_capacity(boxes.len()) };
        if items.is_empty() {
            return bvh;
        }
        bvh.build_recursive(&mut items);
        bvh
    }

    fn build_recursive(&mut self, items: &mut [BuildItem]) -> usize {
        let mut bounds = Aabb::EMPTY;
        let mut cbounds = Aabb::EMPTY;
        for it in items.iter() {
            bounds = bounds.union(&it.bounds);
            cbounds.grow(it.centroid);
        }
        let node_index = self.nodes.len();
        self.nodes.push(BvhNode { min: bounds.min, max: bounds.max, offset: 0, count: 0, axis: 0 });
        let n = items.len();
        let make_leaf = |bvh: &mut Bvh, items: &mut [BuildItem]| {
            let first = bvh.order.len() as u32;
            bvh.order.extend(items.iter().map(|i| i.index));
            bvh.nodes[node_index].offset = first;
            bvh.nodes[node_index].count = items.len() as u16;
        };
        if n <= 1 {
            make_leaf(self, items);
            return node_index;
        }
        let ext = cbounds.extent();
        let axis = if ext.x >= ext.y && ext.x >= ext.z { 0 } else if ext.y >= ext.z { 1 } else { 2 };
        let mid_split = |items: &mut [BuildItem]| {
            let m = items.len() / 2;
            items.select_nth_unstable_by(m, |a, b| a.centroid[axis].partial_cmp(&b.centroid[axis]).unwrap());
            m
        };
        let split = if ext[axis] <= 0.0 {
            if n <= MAX_LEAF {
                make_leaf(self, items);
                return node_index;
            }
            mid_split(items)
        } else {
            // Binned SAH along the widest centroid axis.
            let lo = cbounds.min[axis];
            let scale = BINS as f32 / ext[axis];
            let bin_of = |c: Vec3| (((c[axis] - lo) * scale) as usize).min(BINS - 1);
            let mut bin_bounds = [Aabb::EMPTY; BINS];
            let mut bin_count = [0usize; BINS];
            for it in items.iter() {
                let b = bin_of(it.centroid);
                bin_count[b] += 1;
                bin_bounds[b] = bin_bounds[b].union(&it.bounds);
            }
            let mut right_area = [0.0f32; BINS];
            let mut right_count = [0usize; BINS];
            let mut acc = Aabb::EMPTY;
            let mut cnt = 0;
            for i in (1..BINS).rev() {
                acc = acc.union(&bin_bounds[i]);
                cnt += bin_count[i];
                right_area[i] = acc.surface_area();
                right_count[i] = cnt;
            }
            let mut best = (f32::INFINITY, 0usize);
            let mut acc = Aabb::EMPTY;
            let mut cnt = 0;
            for i in 0..BINS - 1 {
                acc = acc.union(&bin_bounds[i]);
                cnt += bin_count[i];
                if cnt == 0 || right_count[i + 1] == 0 {
                    continue;
                }
                let cost = acc.surface_area() * cnt as f32 + right_area[i + 1] * right_count[i + 1] as f32;
                if cost < best.0 {
                    best = (cost, i);
                }
            }
            let parent_area = bounds.surface_area().max(1e-30);
            let split_cost = TRAVERSAL_COST + INTERSECT_COST * best.0 / parent_area;
            let leaf_cost = INTERSECT_COST * n as f32;
            if n <= MAX_LEAF && leaf_cost <= split_cost {
                make_leaf(self, items);
                return node_index;
            }
            if best.0.is_finite() {
                let mut l = 0;
                for i in 0..n {
                    if bin_of(items[i].centroid) <= best.1 {
                        items.swap(i, l);
                        l += 1;
                    }
                }
                if l == 0 || l == n {
                    mid_split(items)
                } else {
                    l
                }
            } else {
                mid_split(items)
            }
        };
        let (left, right) = items.split_at_mut(split);
        self.build_recursive(left);
        let second = self.build_recursive(right);
        self.nodes[node_index].offset = second as u32;
        self.nodes[node_index].axis = axis as u16;
        node_index
    }

    pub fn bounds(&self) -> Aabb {
        self.nodes.first().map_or(Aabb::EMPTY, |n| Aabb { min: n.min, max: n.max })
    }

    /// Visits leaves front to back along the ray. `leaf(prim, t_max) -> new t_max` may shorten the
    /// ray; returning a negative value stops traversal at once (for occlusion queries).
    #[inline]
    pub fn traverse(&self, o: Vec3, d: Vec3, mut t_max: f32, mut leaf: impl FnMut(u32, f32) -> f32) -> f32 {
        if self.nodes.is_empty() {
            return t_max;
        }
        let inv = Vec3::new(1.0 / d.x, 1.0 / d.y, 1.0 / d.z);
        let neg = [inv.x < 0.0, inv.y < 0.0, inv.z < 0.0];
        let mut stack = [0u32; 64];
        let mut sp = 0usize;
        let mut idx = 0usize;
        loop {
            let node = &self.nodes[idx];
            if slab(node.min, node.max, o, inv, t_max) {
                if node.count > 0 {
                    let first = node.offset as usize;
                    for k in first..first + node.count as usize {
                        t_max = leaf(self.order[k], t_max);
                        if t_max < 0.0 {
                            return t_max;
                        }
                    }
                } else {
                    let (near, far) = if neg[node.axis as usize] { (node.offset as usize, idx + 1) } else { (idx + 1, node.offset as usize) };
                    stack[sp] = far as u32;
                    sp += 1;
                    idx = near;
                    continue;
                }
            }
            if sp == 0 {
                return t_max;
            }
            sp -= 1;
            idx = stack[sp] as usize;
        }
    }
}

#[inline(always)]
fn slab(min: Vec3, max: Vec3, o: Vec3, inv: Vec3, t_max: f32) -> bool {
    let t0 = (min - o) * inv;
    let t1 = (max - o) * inv;
    let tn = t0.min(t1).max_element().max(0.0);
    // Scale the far bound by 1 + 2γ3 so a ray grazing a box face is not lost to rounding (pbrt).
    let tf = t0.max(t1).min_element().min(t_max) * 1.000_000_4;
    tn <= tf
}
