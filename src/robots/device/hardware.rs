//! A device's actuators and sensors: the `rehabsim:` elements of its URDF (namespace
//! `urn:rehabsim`, directly under `<robot>`), read beside what [`crate::model::urdf`] reads.
//!
//! | element | attributes (unit) |
//! |---|---|
//! | `<rehabsim:motor>` | `joint`; `effort_max` (N·m, N for a prismatic joint); `speed_max` (rad/s, m/s; above it the motor gives no torque that speeds it up, default unbounded); `rotor_inertia` (kg·m² reflected through the gear, on a joint whose parent is the fixed world, default 0); `friction` (Coulomb, N·m, default 0) |
//! | `<rehabsim:cable>` | `name`; `anchor` and `attachment` (frames on two different bodies); `f_min`, `f_max` (N); `rate_max` (N/s, default unbounded): an ideal tension element (tension-only, along the line between its ends) |
//! | `<rehabsim:encoder>` | `joint`; `counts` (per revolution, or per metre) |
//! | `<rehabsim:load_cell>` | `name`; `cable` or `brace` (the `[human]` brace is `brace`); `noise` (N, SD, default 0); `cutoff_hz` (first-order filter, 0 = none, default 0) |
//! | `<rehabsim:inclinometer>` | `name`; `link`; `noise_deg` (SD, default 0) |

use crate::error::{Error, Result};
use crate::model::urdf::EXTENSION_NAMESPACE;
use crate::model::PlanarModel;

/// A joint motor.
#[derive(Clone, Debug, PartialEq)]
pub struct Motor {
    /// Its joint's index.
    pub joint: usize,
    /// Largest effort, N·m or N.
    pub effort_max: f64,
    /// Speed above which it gives no effort that speeds it up, rad/s or m/s.
    pub speed_max: f64,
    /// Reflected rotor inertia, kg·m².
    pub rotor_inertia: f64,
    /// Coulomb friction, N·m or N.
    pub friction: f64,
}

/// A cable between a frame fixed to the world (or a body) and a frame on another body.
#[derive(Clone, Debug, PartialEq)]
pub struct Cable {
    /// Its name.
    pub name: String,
    /// The anchor's frame index.
    pub anchor: usize,
    /// The attachment's frame index.
    pub attachment: usize,
    /// Least tension, N.
    pub f_min: f64,
    /// Largest tension, N.
    pub f_max: f64,
    /// Largest rate of change of the tension, N/s.
    pub rate_max: f64,
}

/// A joint encoder.
#[derive(Clone, Debug, PartialEq)]
pub struct Encoder {
    /// Its joint's index.
    pub joint: usize,
    /// Counts per revolution (or metre).
    pub counts: f64,
}

/// What a load cell is in.
#[derive(Clone, Debug, PartialEq)]
pub enum LoadPath {
    /// A cable, by index.
    Cable(usize),
    /// The human's brace.
    Brace,
}

/// A load cell.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadCell {
    /// Its name.
    pub name: String,
    /// What it measures.
    pub path: LoadPath,
    /// Noise SD, N.
    pub noise: f64,
    /// First-order filter cutoff, Hz (0: none).
    pub cutoff_hz: f64,
}

/// An inclinometer: a body's absolute angle.
#[derive(Clone, Debug, PartialEq)]
pub struct Inclinometer {
    /// Its name.
    pub name: String,
    /// The body.
    pub link: usize,
    /// Noise SD, rad.
    pub noise_rad: f64,
}

/// Every actuator and sensor of a device.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Hardware {
    /// Joint motors, in the file's order.
    pub motors: Vec<Motor>,
    /// Cables.
    pub cables: Vec<Cable>,
    /// Encoders.
    pub encoders: Vec<Encoder>,
    /// Load cells.
    pub load_cells: Vec<LoadCell>,
    /// Inclinometers.
    pub inclinometers: Vec<Inclinometer>,
}

/// One element's attributes, with errors naming the file and the element.
struct Element<'a, 'i> {
    node: roxmltree::Node<'a, 'i>,
    file: &'a str,
}

impl Element<'_, '_> {
    fn tag(&self) -> String {
        let attrs: Vec<String> = ["name", "joint"]
            .iter()
            .filter_map(|k| self.node.attribute(*k).map(|v| format!(" {k}=\"{v}\"")))
            .collect();
        format!(
            "<rehabsim:{}{}>",
            self.node.tag_name().name(),
            attrs.join("")
        )
    }
    fn err(&self, message: String) -> Error {
        Error::Urdf {
            file: self.file.to_string(),
            message: format!("{}: {message}", self.tag()),
        }
    }
    fn text(&self, key: &str) -> Result<&str> {
        self.node
            .attribute(key)
            .ok_or_else(|| self.err(format!("missing attribute '{key}'")))
    }
    /// A number ≥ `min` (> `min` when `strict`), or `default` when absent.
    fn number(&self, key: &str, default: Option<f64>, min: f64, unit: &str) -> Result<f64> {
        let v = match (self.node.attribute(key), default) {
            (Some(s), _) => s.trim().parse::<f64>().map_err(|_| {
                self.err(format!("{key}=\"{s}\" is not a number (expected {unit})"))
            })?,
            (None, Some(d)) => return Ok(d),
            (None, None) => return Err(self.err(format!("missing attribute '{key}' ({unit})"))),
        };
        if v.is_nan() || v < min {
            return Err(self.err(format!("{key} = {v} must be at least {min} {unit}")));
        }
        Ok(v)
    }
    fn joint(&self, model: &PlanarModel) -> Result<usize> {
        let name = self.text("joint")?;
        model.joint_index(name).ok_or_else(|| {
            let known: Vec<&str> = model.joints.iter().map(|j| j.name.as_str()).collect();
            self.err(format!(
                "joint '{name}' is not a moving joint of the device; its joints: {}",
                known.join(", ")
            ))
        })
    }
    fn frame(&self, model: &PlanarModel, key: &str) -> Result<usize> {
        let name = self.text(key)?;
        model.frame_index(name).ok_or_else(|| {
            self.err(format!(
                "{key} '{name}' is not a frame (a massless link on a fixed joint)"
            ))
        })
    }
    fn check_attributes(&self, known: &[&str]) -> Result<()> {
        for a in self.node.attributes() {
            if !known.contains(&a.name()) {
                return Err(self.err(format!(
                    "unknown attribute '{}'; expected: {}",
                    a.name(),
                    known.join(", ")
                )));
            }
        }
        Ok(())
    }
}

impl Hardware {
    /// Reads the `rehabsim:` actuator and sensor elements of URDF `text` (from `file`) for
    /// `model`, loaded from the same text.
    pub fn read(text: &str, file: &str, model: &PlanarModel) -> Result<Hardware> {
        let doc = roxmltree::Document::parse(text).map_err(|e| Error::Urdf {
            file: file.into(),
            message: format!("malformed XML: {e}"),
        })?;
        let mut hw = Hardware::default();
        for node in doc
            .root_element()
            .children()
            .filter(|n| n.is_element() && n.tag_name().namespace() == Some(EXTENSION_NAMESPACE))
        {
            let e = Element { node, file };
            match node.tag_name().name() {
                "loop" => {}
                "motor" => hw.motors.push(motor(&e, model)?),
                "cable" => hw.cables.push(cable(&e, model)?),
                "encoder" => {
                    e.check_attributes(&["joint", "counts"])?;
                    hw.encoders.push(Encoder {
                        joint: e.joint(model)?,
                        counts: e.number("counts", None, 1.0, "counts per revolution")?,
                    })
                }
                "inclinometer" => {
                    e.check_attributes(&["name", "link", "noise_deg"])?;
                    let link = e.text("link")?;
                    hw.inclinometers.push(Inclinometer {
                        name: e.text("name")?.into(),
                        link: model
                            .link_index(link)
                            .ok_or_else(|| e.err(format!("link '{link}' is not a body")))?,
                        noise_rad: e.number("noise_deg", Some(0.0), 0.0, "deg")?.to_radians(),
                    })
                }
                "load_cell" => {}
                other => {
                    return Err(e.err(format!(
                        "unknown element '{other}'; the device's elements: motor, cable, encoder, load_cell, inclinometer, loop"
                    )))
                }
            }
        }
        // Load cells name cables, so they are read once every cable is.
        for node in doc.root_element().children().filter(|n| {
            n.is_element()
                && n.tag_name().namespace() == Some(EXTENSION_NAMESPACE)
                && n.tag_name().name() == "load_cell"
        }) {
            let e = Element { node, file };
            hw.load_cells.push(load_cell(&e, &hw.cables)?);
        }
        hw.check(file, model)?;
        Ok(hw)
    }

    fn check(&self, file: &str, model: &PlanarModel) -> Result<()> {
        let err = |message: String| Error::Urdf {
            file: file.into(),
            message,
        };
        for (i, m) in self.motors.iter().enumerate() {
            if self.motors[..i].iter().any(|o| o.joint == m.joint) {
                return Err(err(format!(
                    "<rehabsim:motor joint=\"{}\">: the joint has two motors",
                    model.joints[m.joint].name
                )));
            }
        }
        if self.motors.is_empty() && self.cables.is_empty() {
            return Err(err(
                "the device has no actuator: add a <rehabsim:motor joint=\"..\"/> or a <rehabsim:cable .../>".into(),
            ));
        }
        Ok(())
    }
}

fn motor(e: &Element, model: &PlanarModel) -> Result<Motor> {
    e.check_attributes(&[
        "joint",
        "effort_max",
        "speed_max",
        "rotor_inertia",
        "friction",
    ])?;
    let joint = e.joint(model)?;
    let rotor_inertia = e.number("rotor_inertia", Some(0.0), 0.0, "kg m^2")?;
    let j = &model.joints[joint];
    if rotor_inertia > 0.0 && model.links[j.parent].parent_joint.is_some() {
        return Err(e.err(
            "rotor_inertia is supported on a joint whose parent is the fixed world (the rotor then adds to the child's inertia about the joint)".into(),
        ));
    }
    Ok(Motor {
        joint,
        effort_max: e.number("effort_max", None, 0.0, "N m")?,
        speed_max: e.number("speed_max", Some(f64::INFINITY), 0.0, "rad/s")?,
        rotor_inertia,
        friction: e.number("friction", Some(0.0), 0.0, "N m")?,
    })
}

fn cable(e: &Element, model: &PlanarModel) -> Result<Cable> {
    e.check_attributes(&["name", "anchor", "attachment", "f_min", "f_max", "rate_max"])?;
    let (anchor, attachment) = (e.frame(model, "anchor")?, e.frame(model, "attachment")?);
    let (la, lb) = (model.frames[anchor].link, model.frames[attachment].link);
    if la == lb {
        return Err(e.err(format!(
            "anchor '{}' and attachment '{}' are both on body '{}': a cable pulls two different bodies together",
            model.frames[anchor].name, model.frames[attachment].name, model.links[la].name
        )));
    }
    let f_min = e.number("f_min", None, 0.0, "N")?;
    let f_max = e.number("f_max", None, 0.0, "N")?;
    if f_max <= f_min {
        return Err(e.err(format!("f_max = {f_max} N must exceed f_min = {f_min} N")));
    }
    Ok(Cable {
        name: e.text("name")?.into(),
        anchor,
        attachment,
        f_min,
        f_max,
        rate_max: e.number("rate_max", Some(f64::INFINITY), 0.0, "N/s")?,
    })
}

fn load_cell(e: &Element, cables: &[Cable]) -> Result<LoadCell> {
    e.check_attributes(&["name", "cable", "brace", "noise", "cutoff_hz"])?;
    let path = match (e.node.attribute("cable"), e.node.attribute("brace")) {
        (Some(c), None) => LoadPath::Cable(
            cables
                .iter()
                .position(|k| k.name == c)
                .ok_or_else(|| e.err(format!("cable '{c}' is not a <rehabsim:cable>")))?,
        ),
        (None, Some(_)) => LoadPath::Brace,
        _ => return Err(e.err("give exactly one of 'cable' and 'brace'".into())),
    };
    Ok(LoadCell {
        name: e.text("name")?.into(),
        path,
        noise: e.number("noise", Some(0.0), 0.0, "N")?,
        cutoff_hz: e.number("cutoff_hz", Some(0.0), 0.0, "Hz")?,
    })
}
