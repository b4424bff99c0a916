//! `pathsweep._core`: the Python face of the Rust core. Conversions only; rendering releases the GIL.

use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pathsweep_core::camera::Lens;
use pathsweep_core::error::SceneError;
use pathsweep_core::light::environment::Environment;
use pathsweep_core::geometry::Ray;
use pathsweep_core::math::{Rgb, Vec3};
use pathsweep_core::queries;
use pathsweep_core::render::{render_frame as core_render_frame, render_frame_light_traced, with_threads, RenderSettings};
use pathsweep_core::scene::environment_io::load_environment_map;
use pathsweep_core::scene::gltf_import::load_gltf;
use pathsweep_core::scene::Scene;
use pathsweep_core::time::TimeDomain;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

fn value_error(e: SceneError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

#[pyclass(name = "Scene", module = "pathsweep._core", frozen)]
struct PyScene {
    inner: std::sync::RwLock<Scene>,
}

#[pymethods]
impl PyScene {
    #[staticmethod]
    #[pyo3(signature = (path, camera=None))]
    fn load(py: Python<'_>, path: String, camera: Option<String>) -> PyResult<PyScene> {
        let scene = py
            .allow_threads(|| {
                let desc = load_gltf(&path)?;
                Scene::build(desc, camera.as_deref())
            })
            .map_err(value_error)?;
        Ok(PyScene { inner: std::sync::RwLock::new(scene) })
    }

    fn set_environment_constant(&self, r: f32, g: f32, b: f32) -> PyResult<()> {
        let c = Rgb::new(r, g, b);
        if !(c.is_finite() && c.min_element() >= 0.0) {
            return Err(PyValueError::new_err("--environment: radiance must be finite and non-negative"));
        }
        self.inner.write().unwrap().set_environment(Some(Environment::Constant(c)));
        Ok(())
    }

    fn set_environment_map(&self, py: Python<'_>, path: String, rotation_deg: f32) -> PyResult<()> {
        let env = py.allow_threads(|| load_environment_map(&path, rotation_deg)).map_err(value_error)?;
        self.inner.write().unwrap().set_environment(Some(env));
        Ok(())
    }

    #[getter]
    fn duration(&self) -> f32 {
        self.inner.read().unwrap().duration
    }

    #[getter]
    fn aspect(&self) -> f32 {
        let s = self.inner.read().unwrap();
        s.info.cameras.iter().find(|c| c.0 == s.camera_name).and_then(|c| c.2).unwrap_or(1.0)
    }

    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.inner.read().unwrap().warnings.clone()
    }

    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.inner.read().unwrap();
        let d = PyDict::new(py);
        let cams = PyList::empty(py);
        for (name, lens, aspect, animated) in &s.info.cameras {
            let c = PyDict::new(py);
            c.set_item("name", name)?;
            match lens {
                Lens::Perspective { yfov } => {
                    c.set_item("type", "perspective")?;
                    c.set_item("yfov", yfov)?;
                }
                Lens::Orthographic { ymag } => {
                    c.set_item("type", "orthographic")?;
                    c.set_item("ymag", ymag)?;
                }
            }
            c.set_item("aspect", aspect)?;
            c.set_item("animated", animated)?;
            cams.append(c)?;
        }
        d.set_item("cameras", cams)?;
        let meshes = PyList::empty(py);
        for (name, tris, instances, deformation) in &s.info.meshes {
            let m = PyDict::new(py);
            m.set_item("name", name)?;
            m.set_item("triangles", tris)?;
            m.set_item("instances", instances)?;
            m.set_item("deformation", deformation)?;
            meshes.append(m)?;
        }
        d.set_item("meshes", meshes)?;
        let mats = PyList::empty(py);
        for (name, mapping) in &s.info.materials {
            let m = PyDict::new(py);
            m.set_item("name", name)?;
            m.set_item("mapping", mapping)?;
            mats.append(m)?;
        }
        d.set_item("materials", mats)?;
        let lights = PyList::empty(py);
        for (kind, name, desc) in &s.info.lights {
            let m = PyDict::new(py);
            m.set_item("kind", kind)?;
            m.set_item("name", name)?;
            m.set_item("description", desc)?;
            lights.append(m)?;
        }
        d.set_item("lights", lights)?;
        d.set_item("light_selection_bins", s.lights.selection_bins())?;
        let chans = PyList::empty(py);
        for c in &s.info.channels {
            let m = PyDict::new(py);
            m.set_item("animation", &c.animation)?;
            m.set_item("target", &c.target)?;
            m.set_item("node", &c.node)?;
            m.set_item("path", &c.path)?;
            m.set_item("interpolation", &c.interpolation)?;
            m.set_item("keys", c.keys)?;
            m.set_item("start", c.start)?;
            m.set_item("end", c.end)?;
            chans.append(m)?;
        }
        d.set_item("channels", chans)?;
        d.set_item("duration", s.duration)?;
        d.set_item("camera", &s.camera_name)?;
        d.set_item("warnings", &s.warnings)?;
        Ok(d)
    }
}

/// Per-pixel sums of samples spp_start..spp_start+spp_count for one frame, path traced
/// (method "pt") or light traced ("lt": that many light paths per pixel, on the same scale).
#[pyfunction]
#[pyo3(signature = (scene, frame, width, height, spp_start, spp_count, fps, shutter, max_depth, seed, nee, threads, method="pt"))]
#[allow(clippy::too_many_arguments)]
fn render_frame<'py>(
    py: Python<'py>,
    scene: &PyScene,
    frame: u32,
    width: u32,
    height: u32,
    spp_start: u32,
    spp_count: u32,
    fps: f64,
    shutter: f64,
    max_depth: u32,
    seed: u64,
    nee: bool,
    threads: usize,
    method: &str,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyDict>)> {
    if width == 0 || height == 0 || spp_count == 0 || max_depth == 0 || !(fps > 0.0) || !(0.0..=1.0).contains(&shutter) {
        return Err(PyValueError::new_err("render_frame: invalid settings"));
    }
    let render = match method {
        "pt" => core_render_frame,
        "lt" => render_frame_light_traced,
        other => return Err(PyValueError::new_err(format!("render_frame: method must be pt or lt, got {other:?}"))),
    };
    let settings = RenderSettings { width, height, spp_start, spp_count, max_depth, seed, nee, time: TimeDomain::new(fps, shutter) };
    let result = py.allow_threads(|| {
        let guard = scene.inner.read().unwrap();
        with_threads(threads, || render(&guard, frame, &settings))
    });
    let arr = PyArray1::from_vec(py, result.film.sums).reshape([height as usize, width as usize, 3])?;
    let stats = PyDict::new(py);
    stats.set_item("rays", result.rays)?;
    stats.set_item("samples", result.samples)?;
    stats.set_item("invalid", result.invalid)?;
    Ok((arr.into_any(), stats))
}

/// Ray i of (N, 3) origin and direction arrays (C order), with t_max one value or one per ray,
/// at `time`.
struct RayArrays<'a> {
    o: &'a [f32],
    d: &'a [f32],
    t_max: &'a [f32],
    time: f64,
}

impl<'a> RayArrays<'a> {
    fn new(origins: &'a PyReadonlyArray2<f32>, directions: &'a PyReadonlyArray2<f32>, t_max: &'a [f32], time: f64) -> PyResult<Self> {
        let (shape_o, shape_d) = (origins.shape(), directions.shape());
        let n = shape_o[0];
        if shape_o[1] != 3 || shape_d != shape_o || !(t_max.len() == 1 || t_max.len() == n) {
            return Err(PyValueError::new_err(format!("rays: origins {shape_o:?} and directions {shape_d:?} must both be (N, 3), t_max one value or N")));
        }
        Ok(RayArrays { o: origins.as_slice()?, d: directions.as_slice()?, t_max, time })
    }

    fn len(&self) -> usize {
        self.o.len() / 3
    }

    fn ray(&self, i: usize) -> Ray {
        let v = |a: &[f32]| Vec3::new(a[3 * i], a[3 * i + 1], a[3 * i + 2]);
        Ray::segment(v(self.o), v(self.d), self.t_max[if self.t_max.len() == 1 { 0 } else { i }], self.time)
    }
}

/// Closest hits: (t, instance, primitive) arrays; t is inf and the indices -1 where nothing is hit.
#[pyfunction]
#[pyo3(signature = (scene, origins, directions, time, threads))]
fn trace_rays<'py>(
    py: Python<'py>,
    scene: &PyScene,
    origins: PyReadonlyArray2<'py, f32>,
    directions: PyReadonlyArray2<'py, f32>,
    time: f64,
    threads: usize,
) -> PyResult<(Bound<'py, PyArray1<f32>>, Bound<'py, PyArray1<i64>>, Bound<'py, PyArray1<i64>>)> {
    let rays = RayArrays::new(&origins, &directions, &[f32::INFINITY], time)?;
    let n = rays.len();
    let (mut t, mut instance, mut prim) = (vec![0.0f32; n], vec![0i64; n], vec![0i64; n]);
    py.allow_threads(|| {
        let guard = scene.inner.read().unwrap();
        with_threads(threads, || queries::closest_hit_columns(&guard, |i| rays.ray(i), &mut t, &mut instance, &mut prim))
    });
    Ok((PyArray1::from_vec(py, t), PyArray1::from_vec(py, instance), PyArray1::from_vec(py, prim)))
}

/// Whether something blocks each segment (0, t_max) of the rays: a bool array.
#[pyfunction]
#[pyo3(signature = (scene, origins, directions, t_max, time, threads))]
fn occluded_rays<'py>(
    py: Python<'py>,
    scene: &PyScene,
    origins: PyReadonlyArray2<'py, f32>,
    directions: PyReadonlyArray2<'py, f32>,
    t_max: PyReadonlyArray1<'py, f32>,
    time: f64,
    threads: usize,
) -> PyResult<Bound<'py, PyArray1<bool>>> {
    let rays = RayArrays::new(&origins, &directions, t_max.as_slice()?, time)?;
    let mut blocked = vec![false; rays.len()];
    py.allow_threads(|| {
        let guard = scene.inner.read().unwrap();
        with_threads(threads, || queries::occlusions(&guard, |i| rays.ray(i), &mut blocked))
    });
    Ok(PyArray1::from_vec(py, blocked))
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyScene>()?;
    m.add_function(wrap_pyfunction!(render_frame, m)?)?;
    m.add_function(wrap_pyfunction!(trace_rays, m)?)?;
    m.add_function(wrap_pyfunction!(occluded_rays, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
