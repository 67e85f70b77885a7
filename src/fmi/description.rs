//! `modelDescription.xml` of an FMU (FMI 2.0, co-simulation) from its [`Layout`].

use super::{Causality, Layout, MODEL_IDENTIFIER};

/// SI base-unit exponents (kg, m, s, rad) of the units the robots declare.
const UNITS: &[(&str, [i32; 4])] = &[
    ("N", [1, 1, -2, 0]),
    ("N.m", [1, 2, -2, 0]),
    ("N/m", [1, 0, -2, 0]),
    ("N.s/m", [1, 0, -1, 0]),
    ("N.m/rad", [1, 2, -2, -1]),
    ("N.m.s/rad", [1, 2, -1, -1]),
    ("rad", [0, 0, 0, 1]),
    ("rad/s", [0, 0, -1, 1]),
    ("m", [0, 1, 0, 0]),
    ("m/s", [0, 1, -1, 0]),
    ("m/s2", [0, 1, -2, 0]),
    ("kg", [1, 0, 0, 0]),
    ("kg.m2", [1, 2, 0, 0]),
    ("s", [0, 0, 1, 0]),
];

/// Whether `unit` is one the description can define.
pub fn known_unit(unit: &str) -> bool {
    unit.is_empty() || UNITS.iter().any(|(u, _)| *u == unit)
}

/// Escapes text for an XML attribute.
pub fn escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\n' => o.push(' '),
            c => o.push(c),
        }
    }
    o
}

/// The description's GUID for a layout and the scenario text: a CRC32 over both.
pub fn guid(layout: &Layout, scenario_text: &str) -> String {
    let mut bytes = scenario_text.as_bytes().to_vec();
    for v in &layout.reals {
        bytes.extend_from_slice(v.signal.name.as_bytes());
        bytes.extend_from_slice(&v.signal.start.to_le_bytes());
    }
    bytes.extend_from_slice(layout.mode.word().as_bytes());
    format!(
        "{{rehabsim-{:08x}-{:08x}}}",
        super::zip::crc32(&bytes),
        bytes.len()
    )
}

/// `modelDescription.xml` of an FMU named `model_name` (its scenario's name) with `layout`.
pub fn xml(layout: &Layout, model_name: &str, description: &str, guid: &str) -> String {
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    x.push_str(&format!(
        "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{}\" guid=\"{}\" description=\"{}\" generationTool=\"rehabsim {}\" variableNamingConvention=\"structured\" numberOfEventIndicators=\"0\">\n",
        escape(model_name),
        escape(guid),
        escape(description),
        env!("CARGO_PKG_VERSION")
    ));
    x.push_str(&format!(
        "  <CoSimulation modelIdentifier=\"{MODEL_IDENTIFIER}\" canHandleVariableCommunicationStepSize=\"true\" canInterpolateInputs=\"false\" canGetAndSetFMUstate=\"false\" canSerializeFMUstate=\"false\" providesDirectionalDerivative=\"false\" canNotUseMemoryManagementFunctions=\"true\"/>\n"
    ));
    let used: Vec<&str> = UNITS
        .iter()
        .map(|(u, _)| *u)
        .filter(|u| layout.reals.iter().any(|v| v.signal.unit == *u))
        .collect();
    if !used.is_empty() {
        x.push_str("  <UnitDefinitions>\n");
        for (u, e) in UNITS.iter().filter(|(u, _)| used.contains(u)) {
            let mut base = String::new();
            for (name, k) in ["kg", "m", "s", "rad"].iter().zip(e) {
                if *k != 0 {
                    base.push_str(&format!(" {name}=\"{k}\""));
                }
            }
            x.push_str(&format!(
                "    <Unit name=\"{u}\"><BaseUnit{base}/></Unit>\n"
            ));
        }
        x.push_str("  </UnitDefinitions>\n");
    }
    x.push_str("  <DefaultExperiment startTime=\"0.0\" stepSize=\"");
    x.push_str(&format!("{:?}\"/>\n", layout.period_s));
    x.push_str("  <ModelVariables>\n");
    for (vr, v) in layout.reals.iter().enumerate() {
        let (causality, variability, initial, start) = match v.causality {
            Causality::Input => ("input", "continuous", "", true),
            Causality::Output | Causality::Truth => ("output", "continuous", "", false),
            Causality::Constant => (
                "calculatedParameter",
                "fixed",
                " initial=\"calculated\"",
                false,
            ),
            Causality::Parameter => ("parameter", "fixed", " initial=\"exact\"", true),
        };
        x.push_str(&format!(
            "    <ScalarVariable name=\"{}\" valueReference=\"{vr}\" description=\"{}\" causality=\"{causality}\" variability=\"{variability}\"{initial}>\n",
            escape(&v.signal.name),
            escape(&v.signal.description)
        ));
        let unit = match v.signal.unit {
            "" => String::new(),
            u => format!(" unit=\"{u}\""),
        };
        let start = match start {
            true => format!(" start=\"{:?}\"", v.signal.start),
            false => String::new(),
        };
        x.push_str(&format!(
            "      <Real{unit}{start}/>\n    </ScalarVariable>\n"
        ));
    }
    x.push_str(
        "    <ScalarVariable name=\"rrd\" valueReference=\"0\" description=\"The Rerun recording the FMU writes when it terminates (empty: none)\" causality=\"parameter\" variability=\"fixed\" initial=\"exact\">\n      <String start=\"\"/>\n    </ScalarVariable>\n",
    );
    x.push_str("  </ModelVariables>\n  <ModelStructure>\n");
    unknowns(
        &mut x,
        layout,
        "Outputs",
        &[Causality::Output, Causality::Truth],
    );
    unknowns(
        &mut x,
        layout,
        "InitialUnknowns",
        &[Causality::Output, Causality::Truth, Causality::Constant],
    );
    x.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    x
}

/// A `ModelStructure` list (`Outputs`, `InitialUnknowns`) of the variables of `causalities`, by
/// their 1-based index among the model variables; nothing when there is none.
fn unknowns(x: &mut String, layout: &Layout, element: &str, causalities: &[Causality]) {
    let of: Vec<usize> = (0..layout.reals.len())
        .filter(|&i| causalities.contains(&layout.reals[i].causality))
        .collect();
    if of.is_empty() {
        return;
    }
    x.push_str(&format!("    <{element}>\n"));
    for i in of {
        x.push_str(&format!("      <Unknown index=\"{}\"/>\n", i + 1));
    }
    x.push_str(&format!("    </{element}>\n"));
}
