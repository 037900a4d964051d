//! `skelfix.Recording`: a recording held as the library's own [`Sequence`], so reading,
//! refining and writing pass it on unchanged (the source's joint set and tracking states
//! included) and the arrays are made only when Python asks for them.

use crate::errors::to_py;
use numpy::{
    PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use skelfix::io::{arrays, JointMap};
use skelfix::{JointId, Sequence};
use std::collections::BTreeMap;

/// A skeleton recording: frame times and Kinect v2 joints.
///
/// Units: seconds and metres, Kinect v2 camera directions (x to the sensor's left, y up,
/// z away from the sensor). `joints` lists the joints the source carries, in Kinect v2 SDK
/// order (SpineBase = 0 ... ThumbRight = 24, `skelfix.JOINTS`); `positions` and `states` have
/// one column per entry of `joints`. The arrays are read-only copies: build a new recording
/// with `Recording.from_arrays` to change data.
#[pyclass(frozen, module = "skelfix", name = "Recording")]
pub struct Recording {
    pub seq: Sequence,
}

/// Marks an array read-only: writing to a copy would otherwise be silently lost.
fn read_only<'py, T>(a: Bound<'py, T>) -> PyResult<Bound<'py, T>> {
    a.as_any().getattr("flags")?.setattr("writeable", false)?;
    Ok(a)
}

/// `obj` as a C-contiguous numpy array of `dtype` with `ndim` dimensions; `name` and `shape`
/// (as the docs write it) are for the message.
pub fn array<'py, T: numpy::Element>(
    obj: &Bound<'py, PyAny>,
    dtype: &str,
    ndim: usize,
    name: &str,
    shape: &str,
) -> PyResult<PyReadonlyArrayDyn<'py, T>> {
    let np = obj.py().import("numpy")?;
    let a = np.call_method1("ascontiguousarray", (obj, dtype))?;
    let a: PyReadonlyArrayDyn<'py, T> = a
        .extract()
        .map_err(|_| PyValueError::new_err(format!("{name} must be a numeric array {shape}")))?;
    if a.ndim() != ndim {
        return Err(PyValueError::new_err(format!(
            "{name} must be {shape}, got shape {:?}",
            a.shape()
        )));
    }
    Ok(a)
}

/// States as SDK codes: any integer array, checked before narrowing to u8 (so 258 is refused,
/// not read as 2).
fn state_codes(
    obj: &Bound<'_, PyAny>,
    ndim: usize,
    shape: &str,
) -> PyResult<(Vec<usize>, Vec<u8>)> {
    let a = array::<i64>(obj, "int64", ndim, "states", shape)?;
    let dims = a.shape().to_vec();
    let codes = a
        .as_slice()?
        .iter()
        .enumerate()
        .map(|(k, &c)| {
            u8::try_from(c).ok().filter(|c| *c <= 2).ok_or_else(|| {
                PyValueError::new_err(format!(
                    "states: value {c} at flat index {k} is not 0 (not tracked), 1 (inferred) or 2 (tracked)"
                ))
            })
        })
        .collect::<PyResult<Vec<u8>>>()?;
    Ok((dims, codes))
}

/// A joint map argument: a built-in id or a JSON map file (as the CLI's `--joint-map`), or a
/// dict {source name: Kinect v2 name}.
pub fn joint_map(obj: &Bound<'_, PyAny>) -> PyResult<JointMap> {
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut joints = BTreeMap::new();
        for (k, v) in d.iter() {
            let (src, dst): (String, String) = (k.extract()?, v.extract()?);
            let j = JointId::from_name(&dst).ok_or_else(|| {
                PyValueError::new_err(format!(
                    "joint map entry {src:?}: {dst:?} is not a Kinect v2 joint name"
                ))
            })?;
            joints.insert(src, j);
        }
        return Ok(JointMap {
            name: "custom".into(),
            joints,
        });
    }
    let s: std::path::PathBuf = obj.extract()?;
    let id = s.to_string_lossy();
    match JointMap::builtin(&id) {
        Some(m) => Ok(m),
        None => JointMap::load(&s).map_err(|e| {
            PyValueError::new_err(format!(
                "{id:?} is neither a built-in joint map ({}) nor a readable map file: {e}",
                JointMap::builtin_ids().join(", ")
            ))
        }),
    }
}

#[pymethods]
impl Recording {
    /// A recording from arrays (data from a camera SDK, a pose estimator, another tool).
    ///
    /// times: (T,) seconds, strictly increasing.
    /// positions: (T, J, 3) metres, Kinect v2 camera directions; NaN (all three) where a
    ///     joint is not tracked.
    /// states: (T, J) 0 not tracked, 1 inferred, 2 tracked; default: tracked where the
    ///     position is finite.
    /// joints: the J source joint names; default: the 25 Kinect v2 joints in SDK order.
    /// joint_map: how source names land on Kinect v2 joints: a built-in id ("kinect-v1",
    ///     "azure-kinect", "cmu-3dsmax", ...), a JSON map file, or a dict {source: Kinect v2
    ///     name}; source joints the map does not cover are left out. Without a map the names
    ///     must be Kinect v2 names.
    #[staticmethod]
    #[pyo3(signature = (times, positions, states=None, joints=None, joint_map=None))]
    fn from_arrays(
        py: Python<'_>,
        times: &Bound<'_, PyAny>,
        positions: &Bound<'_, PyAny>,
        states: Option<&Bound<'_, PyAny>>,
        joints: Option<Vec<String>>,
        joint_map: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Recording> {
        let t = array::<f64>(times, "float64", 1, "times", "(T,)")?;
        let p = array::<f64>(positions, "float64", 3, "positions", "(T, J, 3)")?;
        let names: Vec<String> =
            joints.unwrap_or_else(|| JointId::ALL.iter().map(|j| j.name().to_string()).collect());
        let shape = p.shape().to_vec();
        if shape[0] != t.len() || shape[1] != names.len() || shape[2] != 3 {
            return Err(PyValueError::new_err(format!(
                "positions has shape {shape:?}, expected ({}, {}, 3) for {} times and {} joints",
                t.len(),
                names.len(),
                t.len(),
                names.len()
            )));
        }
        let codes = match states {
            Some(s) => {
                let (dims, codes) = state_codes(s, 2, "(T, J)")?;
                if dims != shape[..2] {
                    return Err(PyValueError::new_err(format!(
                        "states has shape {dims:?}, positions {shape:?}: expected ({}, {})",
                        shape[0], shape[1]
                    )));
                }
                Some(codes)
            }
            None => None,
        };
        let map = joint_map.map(self::joint_map).transpose()?;
        let (t, p) = (t.as_slice()?, p.as_slice()?);
        let names: Vec<&str> = names.iter().map(String::as_str).collect();
        let seq = py
            .detach(|| arrays::from_arrays(t, p, codes.as_deref(), &names, map.as_ref()))
            .map_err(to_py)?;
        Ok(Recording { seq })
    }

    /// A recording from MediaPipe Pose world landmarks (`pose_world_landmarks`).
    ///
    /// times: (T,) seconds, strictly increasing.
    /// landmarks: (T, 33, 3) metres in MediaPipe's order and directions (origin at the hips,
    ///     y down); NaN (all three) where a landmark is not given.
    /// visibility: (T, 33) min(visibility, presence) in [0, 1]; default 1. At least 0.5 is
    ///     tracked, at least 0.1 inferred, below that not tracked.
    /// The Kinect v2 joints are made as the `mediapipe` file reader makes them (spine, head and
    /// neck derived; hand tips not tracked).
    #[staticmethod]
    #[pyo3(signature = (times, landmarks, visibility=None))]
    fn from_mediapipe(
        py: Python<'_>,
        times: &Bound<'_, PyAny>,
        landmarks: &Bound<'_, PyAny>,
        visibility: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Recording> {
        let t = array::<f64>(times, "float64", 1, "times", "(T,)")?;
        let l = array::<f64>(landmarks, "float64", 3, "landmarks", "(T, 33, 3)")?;
        let want = [t.len(), skelfix::io::mediapipe::LANDMARKS.len(), 3];
        if l.shape() != want {
            return Err(PyValueError::new_err(format!(
                "landmarks has shape {:?}, expected {want:?}",
                l.shape()
            )));
        }
        let v = visibility
            .map(|v| array::<f64>(v, "float64", 2, "visibility", "(T, 33)"))
            .transpose()?;
        if let Some(v) = &v {
            if v.shape() != &want[..2] {
                return Err(PyValueError::new_err(format!(
                    "visibility has shape {:?}, expected {:?}",
                    v.shape(),
                    &want[..2]
                )));
            }
        }
        let (t, l) = (t.as_slice()?, l.as_slice()?);
        let v = v.as_ref().map(|v| v.as_slice()).transpose()?;
        let seq = py
            .detach(|| arrays::from_mediapipe(t, l, v))
            .map_err(to_py)?;
        Ok(Recording { seq })
    }

    /// Frame times, seconds, (T,).
    #[getter]
    fn times<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let t: Vec<f64> = self.seq.frames.iter().map(|f| f.time).collect();
        read_only(PyArray1::from_vec(py, t))
    }

    /// Joint positions, metres, (T, J, 3) in the order of `joints`; NaN where not tracked.
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let joints: Vec<JointId> = self.seq.joints.iter().collect();
        let mut v = Vec::with_capacity(self.seq.len() * joints.len() * 3);
        for f in &self.seq.frames {
            for j in &joints {
                match f.get(*j) {
                    Some(p) => v.extend([p.x, p.y, p.z]),
                    None => v.extend([f64::NAN; 3]),
                }
            }
        }
        let a = PyArray1::from_vec(py, v).reshape([self.seq.len(), joints.len(), 3])?;
        read_only(a)
    }

    /// Tracking states, (T, J) uint8: 0 not tracked, 1 inferred, 2 tracked.
    #[getter]
    fn states<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<u8>>> {
        let joints: Vec<JointId> = self.seq.joints.iter().collect();
        let v: Vec<u8> = self
            .seq
            .frames
            .iter()
            .flat_map(|f| joints.iter().map(|j| f.state(*j).code()))
            .collect();
        read_only(PyArray1::from_vec(py, v).reshape([self.seq.len(), joints.len()])?)
    }

    /// The Kinect v2 joints the source carries, in SDK order (the J axis of `positions`).
    #[getter]
    fn joints(&self) -> Vec<&'static str> {
        self.seq.joints.iter().map(JointId::name).collect()
    }

    /// Frame rate from the median frame interval, Hz (None with fewer than two frames).
    #[getter]
    fn rate_hz(&self) -> Option<f64> {
        self.seq.rate()
    }

    /// The format it was read from ("skelfix-csv", "kinect-v1-csv", "arrays", ...).
    #[getter]
    fn format(&self) -> String {
        self.seq.source.format.clone()
    }

    /// The source's joint set ("kinect-v2", "kinect-v1", "mediapipe-pose", ...).
    #[getter]
    fn joint_set(&self) -> String {
        self.seq.source.joint_set.clone()
    }

    fn __len__(&self) -> usize {
        self.seq.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "Recording({} frames, {} joints, {}, {:.3} s, from {})",
            self.seq.len(),
            self.seq.joints.len(),
            self.seq
                .rate()
                .map_or("no rate".to_string(), |r| format!("{r:.1} Hz")),
            self.seq.duration(),
            self.seq.source.format
        )
    }

    /// Equal frames (times, positions, states), joints and source.
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<Recording>()
            .is_ok_and(|o| o.get().seq == self.seq)
    }
}
