//! Which execution provider and precision serve a model. The fast path is
//! ONNX Runtime's OpenVINO plugin EP, in bf16 where the CPU computes bf16
//! natively (AMX or AVX512-BF16); the CPU EP in f32 is the path that
//! always works. `auto` tries the fast path first and falls back per model
//! (plugin missing or broken, model that does not compile, reference check
//! out of tolerance); a forced choice is honoured or refused, never
//! silently replaced.

use std::fmt;

use serde::Serialize;

use crate::error::ModelError;

/// `--ep`: the execution provider asked for.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum EpChoice {
    /// OpenVINO when its plugin loads, else the CPU EP.
    #[default]
    Auto,
    /// The OpenVINO plugin EP; unusable is an error.
    Openvino,
    /// ONNX Runtime's default CPU EP.
    Cpu,
}

/// `--precision`: the inference precision asked for.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PrecisionChoice {
    /// bf16 where the CPU has AMX or AVX512-BF16 (OpenVINO only), else f32.
    #[default]
    Auto,
    F32,
    Bf16,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Ep {
    Openvino,
    Cpu,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Precision {
    F32,
    Bf16,
}

/// One way to run a model: the EP and its precision.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Backend {
    pub ep: Ep,
    pub precision: Precision,
}

impl Backend {
    pub const CPU_F32: Backend = Backend {
        ep: Ep::Cpu,
        precision: Precision::F32,
    };
    pub const OPENVINO_F32: Backend = Backend {
        ep: Ep::Openvino,
        precision: Precision::F32,
    };
    pub const OPENVINO_BF16: Backend = Backend {
        ep: Ep::Openvino,
        precision: Precision::Bf16,
    };

    pub fn ep_name(&self) -> &'static str {
        match self.ep {
            Ep::Openvino => "openvino",
            Ep::Cpu => "cpu",
        }
    }

    pub fn precision_name(&self) -> &'static str {
        match self.precision {
            Precision::F32 => "f32",
            Precision::Bf16 => "bf16",
        }
    }
}

impl fmt::Display for Backend {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}-{}", self.ep_name(), self.precision_name())
    }
}

/// Whether this CPU computes bf16 natively: AVX512-BF16, or AMX (which the
/// kernel must also enable: Linux lists `amx_bf16` only then).
pub fn cpu_has_native_bf16() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512bf16") {
            return true;
        }
        // `is_x86_feature_detected!("amx-bf16")` is not stable yet.
        std::fs::read_to_string("/proc/cpuinfo").is_ok_and(|s| {
            s.lines()
                .filter(|l| l.starts_with("flags"))
                .any(|l| l.split_whitespace().any(|f| f == "amx_bf16"))
        })
    }
    #[cfg(not(target_arch = "x86_64"))]
    false
}

/// The backends to try for every model, best first, or why the choice
/// cannot be served at all. `openvino` is whether the plugin registered
/// (its error otherwise).
pub fn plan(
    ep: EpChoice,
    precision: PrecisionChoice,
    openvino: Result<(), &str>,
    native_bf16: bool,
) -> Result<Vec<Backend>, ModelError> {
    let unusable = |why: String| Err(ModelError::Backend(why));
    if ep == EpChoice::Cpu && precision == PrecisionChoice::Bf16 {
        return unusable(
            "--precision bf16 needs the OpenVINO EP (--ep openvino or auto); the CPU EP runs f32 only"
                .into(),
        );
    }
    if ep == EpChoice::Openvino
        && let Err(why) = openvino
    {
        return unusable(format!("--ep openvino: {why}"));
    }
    let mut out = Vec::new();
    if ep != EpChoice::Cpu && openvino.is_ok() {
        let bf16 = match precision {
            PrecisionChoice::Auto => native_bf16,
            PrecisionChoice::Bf16 => true,
            PrecisionChoice::F32 => false,
        };
        if bf16 {
            out.push(Backend::OPENVINO_BF16);
        }
        // Precision forced: no other precision; auto: f32 when bf16 fails.
        if precision != PrecisionChoice::Bf16 {
            out.push(Backend::OPENVINO_F32);
        }
    }
    if ep != EpChoice::Openvino && precision != PrecisionChoice::Bf16 {
        out.push(Backend::CPU_F32);
    }
    if out.is_empty() {
        // ep auto + bf16 forced with no plugin.
        let why = openvino.err().unwrap_or("unavailable");
        return unusable(format!("--precision bf16 needs the OpenVINO EP: {why}"));
    }
    Ok(out)
}

/// The OpenVINO `load_config` for a precision and thread count: the plugin
/// reads precision and threads from here, not from provider options.
pub fn openvino_load_config(precision: Precision, threads: usize) -> String {
    let mut cpu = serde_json::Map::new();
    let hint = match precision {
        Precision::F32 => "f32",
        Precision::Bf16 => "bf16",
    };
    cpu.insert("INFERENCE_PRECISION_HINT".into(), hint.into());
    if threads > 0 {
        cpu.insert("INFERENCE_NUM_THREADS".into(), threads.to_string().into());
    }
    serde_json::json!({ "CPU": cpu }).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    const OK: Result<(), &str> = Ok(());
    const MISSING: Result<(), &str> = Err("plugin not found");

    #[test]
    fn auto_prefers_bf16_on_native_cpus_and_falls_back() {
        let p = plan(EpChoice::Auto, PrecisionChoice::Auto, OK, true).unwrap();
        assert_eq!(
            p,
            [
                Backend::OPENVINO_BF16,
                Backend::OPENVINO_F32,
                Backend::CPU_F32
            ]
        );
        // A CPU without bf16 units: f32 (OpenVINO emulating bf16 is slower).
        let p = plan(EpChoice::Auto, PrecisionChoice::Auto, OK, false).unwrap();
        assert_eq!(p, [Backend::OPENVINO_F32, Backend::CPU_F32]);
        let p = plan(EpChoice::Auto, PrecisionChoice::Auto, MISSING, true).unwrap();
        assert_eq!(p, [Backend::CPU_F32]);
    }

    #[test]
    fn forced_choices_are_honoured_or_refused() {
        let p = plan(EpChoice::Openvino, PrecisionChoice::Auto, OK, true).unwrap();
        assert_eq!(p, [Backend::OPENVINO_BF16, Backend::OPENVINO_F32]);
        let p = plan(EpChoice::Openvino, PrecisionChoice::Bf16, OK, false).unwrap();
        assert_eq!(p, [Backend::OPENVINO_BF16]);
        let p = plan(EpChoice::Cpu, PrecisionChoice::Auto, OK, true).unwrap();
        assert_eq!(p, [Backend::CPU_F32]);
        let p = plan(EpChoice::Auto, PrecisionChoice::F32, OK, true).unwrap();
        assert_eq!(p, [Backend::OPENVINO_F32, Backend::CPU_F32]);
        let e = plan(EpChoice::Openvino, PrecisionChoice::Auto, MISSING, true).unwrap_err();
        assert!(
            e.to_string().contains("--ep openvino: plugin not found"),
            "{e}"
        );
        let e = plan(EpChoice::Cpu, PrecisionChoice::Bf16, OK, true).unwrap_err();
        assert!(e.to_string().contains("CPU EP runs f32 only"), "{e}");
        let e = plan(EpChoice::Auto, PrecisionChoice::Bf16, MISSING, true).unwrap_err();
        assert!(e.to_string().contains("plugin not found"), "{e}");
    }

    #[test]
    fn load_config_carries_precision_and_threads() {
        let c = openvino_load_config(Precision::Bf16, 2);
        assert_eq!(
            c,
            r#"{"CPU":{"INFERENCE_NUM_THREADS":"2","INFERENCE_PRECISION_HINT":"bf16"}}"#
        );
        assert!(!openvino_load_config(Precision::F32, 0).contains("THREADS"));
    }
}
