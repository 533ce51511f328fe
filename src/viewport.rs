//! The viewport: where the camera is. Accepts the original web app's string
//! `{"dist": 150, "rotation": [[…],[…],[…]]}` verbatim, plus optional
//! extensions: `euler` (degrees, R = Rz·Ry·Rx), `pan` (Å) and `fit`
//! (zoom-to-fit). Validation happens here, once.

use glam::{Mat3, Vec2, Vec3};
use serde::{Deserialize, Serialize};

use crate::error::ViewportError;
use crate::geometry::{CLOSEST_Z, FOCAL_PX_AT_1024};

/// Default camera distance of the original CLI (Å).
pub const DEFAULT_DIST: f32 = 150.0;
/// Accepted camera distances (Å). The web app allowed up to 500.
pub const DIST_RANGE: std::ops::RangeInclusive<f32> = 1.0..=5000.0;
/// Tolerance on |RᵀR − I| and |det R − 1|.
pub const ROTATION_TOLERANCE: f32 = 1e-3;
/// Zoom-to-fit leaves this fraction of the image free on each side.
pub const FIT_MARGIN: f32 = 0.02;

#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Euler {
    #[serde(default)]
    pub x: f32,
    #[serde(default)]
    pub y: f32,
    #[serde(default)]
    pub z: f32,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Pan {
    #[serde(default)]
    pub x: f32,
    #[serde(default)]
    pub y: f32,
}

/// The viewport as written by users (all fields optional).
#[derive(Clone, Debug, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ViewportSpec {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dist: Option<f32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rotation: Option<[[f32; 3]; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub euler: Option<Euler>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pan: Option<Pan>,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub fit: bool,
}

/// A validated viewport. With `fit`, `dist` is resolved per structure by
/// [`Viewport::fitted`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Viewport {
    /// x' = R x, rows as in the web app string.
    pub rotation: Mat3,
    pub dist: f32,
    /// Pan in Å: +x right, +y up (the web app's convention).
    pub pan: Vec2,
    pub fit: bool,
}

impl Default for Viewport {
    fn default() -> Self {
        Viewport {
            rotation: Mat3::IDENTITY,
            dist: DEFAULT_DIST,
            pan: Vec2::ZERO,
            fit: false,
        }
    }
}

/// Rotation from Euler angles in degrees, applied X then Y then Z, each new
/// rotation multiplied on the left: R = Rz·Ry·Rx (the original CLI).
pub fn euler_rotation(e: Euler) -> Mat3 {
    Mat3::from_rotation_z(e.z.to_radians())
        * Mat3::from_rotation_y(e.y.to_radians())
        * Mat3::from_rotation_x(e.x.to_radians())
}

fn rows_to_mat3(r: [[f32; 3]; 3]) -> Mat3 {
    // glam is column-major: column j holds r[0][j], r[1][j], r[2][j].
    Mat3::from_cols(
        Vec3::new(r[0][0], r[1][0], r[2][0]),
        Vec3::new(r[0][1], r[1][1], r[2][1]),
        Vec3::new(r[0][2], r[1][2], r[2][2]),
    )
}

fn mat3_to_rows(m: Mat3) -> [[f32; 3]; 3] {
    let t = m.transpose();
    [
        t.x_axis.to_array(),
        t.y_axis.to_array(),
        t.z_axis.to_array(),
    ]
}

fn finite(field: &'static str, v: f32) -> Result<f32, ViewportError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ViewportError::Invalid {
            field,
            message: format!("must be a finite number, got {v}"),
        })
    }
}

impl Viewport {
    /// Parses and validates a viewport JSON string.
    pub fn parse(json: &str) -> Result<Viewport, ViewportError> {
        let spec: ViewportSpec =
            serde_path_to_error::deserialize(&mut serde_json::Deserializer::from_str(json))
                .map_err(|e| match e.path().to_string().as_str() {
                    "." | "?" => ViewportError::Json(e.inner().to_string()),
                    field => ViewportError::Json(format!("field `{field}`: {}", e.inner())),
                })?;
        Viewport::from_spec(&spec)
    }

    pub fn from_spec(spec: &ViewportSpec) -> Result<Viewport, ViewportError> {
        let rotation = match (spec.rotation, spec.euler) {
            (Some(_), Some(_)) => {
                return Err(ViewportError::Invalid {
                    field: "euler",
                    message: "give either `rotation` or `euler`, not both".into(),
                });
            }
            (Some(rows), None) => {
                for v in rows.iter().flatten() {
                    finite("rotation", *v)?;
                }
                let m = rows_to_mat3(rows);
                let d = m.transpose() * m - Mat3::IDENTITY;
                let orthogonality = d.to_cols_array().iter().fold(0.0f32, |a, v| a.max(v.abs()));
                let det = m.determinant();
                if orthogonality > ROTATION_TOLERANCE || (det - 1.0).abs() > ROTATION_TOLERANCE {
                    return Err(ViewportError::NotARotation {
                        orthogonality,
                        det,
                        tolerance: ROTATION_TOLERANCE,
                    });
                }
                m
            }
            (None, Some(e)) => {
                for v in [e.x, e.y, e.z] {
                    finite("euler", v)?;
                }
                euler_rotation(e)
            }
            (None, None) => Mat3::IDENTITY,
        };
        let dist = finite("dist", spec.dist.unwrap_or(DEFAULT_DIST))?;
        if !DIST_RANGE.contains(&dist) {
            return Err(ViewportError::Invalid {
                field: "dist",
                message: format!(
                    "must be between {} and {} Å, got {dist}",
                    DIST_RANGE.start(),
                    DIST_RANGE.end()
                ),
            });
        }
        let pan = spec.pan.unwrap_or_default();
        let pan = Vec2::new(finite("pan", pan.x)?, finite("pan", pan.y)?);
        if pan.abs().max_element() > *DIST_RANGE.end() {
            return Err(ViewportError::Invalid {
                field: "pan",
                message: format!("must be within ±{} Å", DIST_RANGE.end()),
            });
        }
        Ok(Viewport {
            rotation,
            dist,
            pan,
            fit: spec.fit,
        })
    }

    /// The offset added after rotation: (pan.x, −pan.y, dist).
    pub fn offset(&self) -> Vec3 {
        Vec3::new(self.pan.x, -self.pan.y, self.dist)
    }

    /// With `fit`, the smallest distance at which every atom sphere of the
    /// molecule (centred and already rotated by this viewport: `(position,
    /// radius)` pairs) lies inside the image with a small margin (closed
    /// form of the web app's zoom-to-fit; independent of the image size
    /// because the focal length scales with it). Rounded up to 0.1 Å.
    pub fn fitted(&self, rotated: impl IntoIterator<Item = (Vec3, f32)>) -> Viewport {
        if !self.fit {
            return *self;
        }
        let t = (0.5 - FIT_MARGIN) * 1024.0 / FOCAL_PX_AT_1024;
        let mut dist = CLOSEST_Z;
        for (q, r) in rotated {
            let x = (q.x + self.pan.x).abs() + r;
            let y = (q.y - self.pan.y).abs() + r;
            dist = dist.max(x.max(y) / t - q.z);
        }
        let dist = ((dist * 10.0).ceil() / 10.0).clamp(*DIST_RANGE.start(), *DIST_RANGE.end());
        Viewport {
            dist,
            fit: false,
            ..*self
        }
    }

    /// The effective viewport as JSON, in the web app's format plus `pan`
    /// when it is not zero, so callers can paste it back.
    pub fn to_spec(&self) -> ViewportSpec {
        ViewportSpec {
            dist: Some(self.dist),
            rotation: Some(mat3_to_rows(self.rotation)),
            euler: None,
            pan: (self.pan != Vec2::ZERO).then_some(Pan {
                x: self.pan.x,
                y: self.pan.y,
            }),
            fit: self.fit,
        }
    }

    /// Serialized with f32's shortest representation ("146.1", not
    /// "146.10000610351562").
    pub fn to_json(&self) -> String {
        serde_json::to_string(&self.to_spec()).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_web_app_string_verbatim() {
        let v =
            Viewport::parse(r#"{"dist": 150, "rotation": [[0,-1,0],[1,0,0],[0,0,1]]}"#).unwrap();
        assert_eq!(v.dist, 150.0);
        // Row-major input: R · x̂ = first column = (0, 1, 0).
        assert!((v.rotation * Vec3::X - Vec3::Y).length() < 1e-6);
        let back = Viewport::parse(&v.to_json()).unwrap();
        assert_eq!(back, v);
    }

    #[test]
    fn euler_order_is_rz_ry_rx() {
        let v = Viewport::parse(r#"{"euler": {"x": 90, "z": 90}}"#).unwrap();
        // Rx(90) maps ŷ → ẑ, then Rz(90) leaves ẑ alone.
        assert!((v.rotation * Vec3::Y - Vec3::Z).length() < 1e-6);
        // x̂: Rx leaves it, Rz(90) maps it to ŷ.
        assert!((v.rotation * Vec3::X - Vec3::Y).length() < 1e-6);
    }

    #[test]
    fn rejects_bad_viewports_with_measured_deviation() {
        let e = Viewport::parse(r#"{"rotation": [[1,0,0],[0,1,0],[0,0,-1]]}"#).unwrap_err();
        assert!(matches!(e, ViewportError::NotARotation { det, .. } if (det + 1.0).abs() < 1e-6));
        let e = Viewport::parse(r#"{"rotation": [[1.1,0,0],[0,1,0],[0,0,1]]}"#).unwrap_err();
        assert!(
            matches!(e, ViewportError::NotARotation { orthogonality, .. } if (orthogonality - 0.21).abs() < 1e-3)
        );
        assert!(matches!(
            Viewport::parse(r#"{"dist": 0}"#),
            Err(ViewportError::Invalid { field: "dist", .. })
        ));
        assert!(matches!(
            Viewport::parse(r#"{"dist": 9e40}"#),
            Err(ViewportError::Invalid { field: "dist", .. })
        ));
        assert!(Viewport::parse(r#"{"distance": 10}"#).is_err());
        assert!(Viewport::parse(r#"{"rotation": [[1,0,0]]}"#).is_err());
        assert!(Viewport::parse("not json").is_err());
        assert!(
            Viewport::parse(r#"{"euler":{"x":1},"rotation":[[1,0,0],[0,1,0],[0,0,1]]}"#).is_err()
        );
    }

    #[test]
    fn fit_puts_every_sphere_inside_the_margin() {
        let pts = [Vec3::new(-30.0, 0.0, 0.0), Vec3::new(30.0, 10.0, 5.0)];
        let v = Viewport {
            fit: true,
            ..Viewport::default()
        }
        .fitted(pts.iter().map(|p| (*p, 1.7)));
        assert!(!v.fit);
        let t = (0.5 - FIT_MARGIN) * 1024.0 / FOCAL_PX_AT_1024;
        let needed = (30.0 + 1.7) / t;
        assert!(v.dist >= needed && v.dist <= needed + 0.11, "{}", v.dist);
    }
}
