//! Pure lateral slip of the Magic Formula tyre models MF 5.2 / PAC2002, MF 6.1 and MF 6.2, read
//! from a `.tir` file (Pacejka, *Tire and Vehicle Dynamics*, 3rd ed., §4.3.2, Eqs. (4.E19)–(4.E30);
//! the MFeval formulation), at camber 0, without turn slip, generic over the scalar:
//!
//! ```text
//! F'z0 = FNOMIN·LFZO,  dfz = (Fz − F'z0)/F'z0,  dpi = (p − NOMPRES)/NOMPRES  (0 for MF 5.2)
//! Kyα  = PKY1·F'z0·(1 + PPY1·dpi)·sin(PKY4·atan(Fz/(PKY2·(1 + PPY2·dpi)·F'z0)))·LKY
//! SHy  = (PHY1 + PHY2·dfz)·LHY,     SVy = Fz·(PVY1 + PVY2·dfz)·LVY·λ'μy
//! μy   = (PDY1 + PDY2·dfz)·(1 + PPY3·dpi + PPY4·dpi²)·λ*μy,   Dy = μy·Fz,   Cy = PCY1·LCY
//! αy   = α* + SHy,   Ey = (PEY1 + PEY2·dfz)·(1 − PEY3·sgn αy)·LEY  (≤ 1)
//! By   = Kyα/(Cy·Dy + εy),   Fy = Dy·sin(Cy·atan(By·αy − Ey·(By·αy − atan(By·αy)))) + SVy
//! ```
//!
//! with `λ*μy = LMUY` (times a friction scale, see [`MfLateral::force`]), `λ'μy = 10λ*/(1 + 9λ*)`
//! for MF 6.x (MF 5.2: `λ'μy = λ*μy`), `α* = α` (MFeval's default; `tan α` on request) and
//! `εy = 10⁻⁶`. `PKY4` defaults to 2 and the pressure coefficients `PPY*` to 0 when absent
//! (PAC2002 files have neither). Forces are in the file's own sign convention; for ISO-W files
//! (`PKY1 < 0`) a positive slip angle gives a negative `Fy`.

use crate::tir::{TirError, TirFile};
use num_dual::DualNum;
use skidpad_core::fmath;

/// Which Magic Formula the file holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum MfVersion {
    /// MF 5.2 / PAC2002 (no pressure terms).
    Mf52,
    /// MF 6.1.
    Mf61,
    /// MF 6.2 (same pure lateral force as 6.1 at camber 0).
    Mf62,
}

impl MfVersion {
    /// `MF 5.2`, `MF 6.1`, `MF 6.2`.
    pub fn name(self) -> &'static str {
        match self {
            MfVersion::Mf52 => "MF 5.2/PAC2002",
            MfVersion::Mf61 => "MF 6.1",
            MfVersion::Mf62 => "MF 6.2",
        }
    }
}

/// The slip quantity the formula takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum AlphaStar {
    /// `α* = α` (MFeval's default, useMode 111).
    #[default]
    Alpha,
    /// `α* = tan α` (useMode 121).
    Tan,
}

/// The pure lateral force model of one tyre, from a `.tir` file.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MfLateral {
    /// The formula's version.
    pub version: MfVersion,
    /// Nominal load `FNOMIN` \[N\].
    pub fnomin: f64,
    /// Pressure used \[Pa\] (the file's `INFLPRES`, else `NOMPRES`; 0 when neither is given).
    pub pressure: f64,
    /// Nominal pressure `NOMPRES` \[Pa\] (0 when absent: pressure effects off).
    pub nompres: f64,
    /// `α*`.
    pub alpha_star: AlphaStar,
    /// Offsets removed (`PHY*`, `PVY*`, `PEY3` set to 0): a mirror-symmetric tyre.
    pub symmetrised: bool,
    /// `FZMIN`, `FZMAX` of `[VERTICAL_FORCE_RANGE]` (0 and ∞ when absent).
    pub fz_range: (f64, f64),
    c: Coefficients,
}

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
struct Coefficients {
    pcy1: f64,
    pdy1: f64,
    pdy2: f64,
    pey1: f64,
    pey2: f64,
    pey3: f64,
    pky1: f64,
    pky2: f64,
    pky4: f64,
    phy1: f64,
    phy2: f64,
    pvy1: f64,
    pvy2: f64,
    ppy1: f64,
    ppy2: f64,
    ppy3: f64,
    ppy4: f64,
    lfzo: f64,
    lcy: f64,
    lmuy: f64,
    ley: f64,
    lky: f64,
    lhy: f64,
    lvy: f64,
}

const EPSILON_Y: f64 = 1e-6;

impl MfLateral {
    /// The model of a parsed `.tir` file. The version comes from `FITTYP` (`[MODEL]`: 6, 21, 52
    /// → MF 5.2; 61; 62), else from `PROPERTY_FILE_FORMAT` (`PAC2002`, `MF_05`, `MF_52` →
    /// MF 5.2; `MF_61`; `MF_62`); the units must be SI with angles in radians.
    pub fn from_tir(f: &TirFile) -> Result<MfLateral, TirError> {
        let version = version(f)?;
        for (key, ok) in [
            ("ANGLE", &["radian", "radians", "rad"][..]),
            ("LENGTH", &["meter", "metre", "m"][..]),
            ("FORCE", &["newton", "n"][..]),
        ] {
            if let Some(u) = f.string("UNITS", key) {
                if !ok.contains(&u.to_ascii_lowercase().as_str()) {
                    let line = f.entry("UNITS", key).map(|e| e.line).unwrap_or(0);
                    return Err(TirError::Invalid {
                        line,
                        key: key.into(),
                        value: format!("'{u}'"),
                        expected: format!("expected '{}' (SI units)", ok[0]),
                    });
                }
            }
        }
        let lat = "LATERAL_COEFFICIENTS";
        let sc = "SCALING_COEFFICIENTS";
        let req = |s: &str, k: &str, why: &str| -> Result<f64, TirError> {
            f.num(s, k)?.ok_or_else(|| TirError::Missing {
                section: s.into(),
                key: k.into(),
                why: why.into(),
            })
        };
        let opt =
            |s: &str, k: &str, d: f64| -> Result<f64, TirError> { Ok(f.num(s, k)?.unwrap_or(d)) };
        let fnomin = f
            .num("VERTICAL", "FNOMIN")?
            .or(f.num("OPERATING_CONDITIONS", "FNOMIN")?)
            .ok_or_else(|| TirError::Missing {
                section: "VERTICAL".into(),
                key: "FNOMIN".into(),
                why: "the nominal load every coefficient refers to".into(),
            })?;
        positive(f, "VERTICAL", "FNOMIN", fnomin)?;
        let six = version != MfVersion::Mf52;
        let nompres = if six {
            opt("OPERATING_CONDITIONS", "NOMPRES", 0.0)?
        } else {
            0.0
        };
        let pressure = if six {
            opt("OPERATING_CONDITIONS", "INFLPRES", nompres)?
        } else {
            0.0
        };
        let pp = |k: &str| if six { opt(lat, k, 0.0) } else { Ok(0.0) };
        let c = Coefficients {
            pcy1: req(lat, "PCY1", "the shape factor Cy")?,
            pdy1: req(lat, "PDY1", "the lateral friction μy")?,
            pdy2: opt(lat, "PDY2", 0.0)?,
            pey1: opt(lat, "PEY1", 0.0)?,
            pey2: opt(lat, "PEY2", 0.0)?,
            pey3: opt(lat, "PEY3", 0.0)?,
            pky1: req(lat, "PKY1", "the cornering stiffness Kyα")?,
            pky2: req(lat, "PKY2", "the cornering stiffness Kyα")?,
            pky4: opt(lat, "PKY4", 2.0)?,
            phy1: opt(lat, "PHY1", 0.0)?,
            phy2: opt(lat, "PHY2", 0.0)?,
            pvy1: opt(lat, "PVY1", 0.0)?,
            pvy2: opt(lat, "PVY2", 0.0)?,
            ppy1: pp("PPY1")?,
            ppy2: pp("PPY2")?,
            ppy3: pp("PPY3")?,
            ppy4: pp("PPY4")?,
            lfzo: opt(sc, "LFZO", 1.0)?,
            lcy: opt(sc, "LCY", 1.0)?,
            lmuy: opt(sc, "LMUY", 1.0)?,
            ley: opt(sc, "LEY", 1.0)?,
            lky: opt(sc, "LKY", 1.0)?,
            lhy: opt(sc, "LHY", 1.0)?,
            lvy: opt(sc, "LVY", 1.0)?,
        };
        positive(f, sc, "LFZO", c.lfzo)?;
        positive(f, lat, "PCY1", c.pcy1)?;
        if c.pky1 == 0.0 || c.pky2 == 0.0 {
            let k = if c.pky1 == 0.0 { "PKY1" } else { "PKY2" };
            return Err(TirError::Invalid {
                line: f.entry(lat, k).map(|e| e.line).unwrap_or(0),
                key: k.into(),
                value: "0".into(),
                expected: "expected a non-zero cornering-stiffness coefficient".into(),
            });
        }
        if six && nompres < 0.0 {
            positive(f, "OPERATING_CONDITIONS", "NOMPRES", nompres)?;
        }
        let fz_range = (
            f.num("VERTICAL_FORCE_RANGE", "FZMIN")?.unwrap_or(0.0),
            f.num("VERTICAL_FORCE_RANGE", "FZMAX")?
                .unwrap_or(f64::INFINITY),
        );
        Ok(MfLateral {
            version,
            fnomin,
            pressure,
            nompres,
            alpha_star: AlphaStar::Alpha,
            symmetrised: false,
            fz_range,
            c,
        })
    }

    /// Parses `text` (a `.tir` file) into the model.
    pub fn from_tir_str(text: &str) -> Result<MfLateral, TirError> {
        Self::from_tir(&TirFile::parse(text)?)
    }

    /// The same tyre without its offsets (`PHY1`, `PHY2`, `PVY1`, `PVY2`, `PEY3` = 0): `Fy` odd
    /// in `α`, for mirror-symmetric analyses.
    pub fn symmetrised(mut self) -> Self {
        self.symmetrised = true;
        let c = &mut self.c;
        (c.phy1, c.phy2, c.pvy1, c.pvy2, c.pey3) = (0.0, 0.0, 0.0, 0.0, 0.0);
        self
    }

    /// The same tyre with its peak-friction scaling `LMUY` multiplied by `peak` and its
    /// cornering-stiffness scaling `LKY` by `stiffness` (the file's own scaling factors, so the
    /// peak force and the cornering stiffness `Kyα` scale by those factors).
    pub fn scaled(mut self, peak: f64, stiffness: f64) -> Self {
        self.c.lmuy *= peak;
        self.c.lky *= stiffness;
        self
    }

    /// With `α* = tan α` instead of `α`.
    pub fn with_alpha_star(mut self, a: AlphaStar) -> Self {
        self.alpha_star = a;
        self
    }

    /// Whether the file uses the ISO-W convention (`PKY1 < 0`: positive slip angle, negative
    /// force).
    pub fn iso_w(&self) -> bool {
        self.c.pky1 < 0.0
    }

    /// `LMUY` of the file.
    pub fn lmuy(&self) -> f64 {
        self.c.lmuy
    }

    /// `(F'z0, dfz, dpi)` at load `fz`: the nominal load, the load and the pressure increments.
    fn increments(&self, fz: f64) -> (f64, f64, f64) {
        let fz0 = self.fnomin * self.c.lfzo;
        let dpi = if self.version == MfVersion::Mf52 || self.nompres <= 0.0 {
            0.0
        } else {
            (self.pressure - self.nompres) / self.nompres
        };
        (fz0, (fz - fz0) / fz0, dpi)
    }

    /// Lateral force `Fy` \[N\] in the file's convention at slip angle `alpha` \[rad\] and load
    /// `fz` \[N\], with `peak` multiplying `LMUY` (a friction scale that changes the peak and
    /// keeps the cornering stiffness; 1 for the file as it is).
    pub fn force<S: DualNum<Primitive = f64> + Copy>(&self, alpha: S, fz: f64, peak: S) -> S {
        let c = &self.c;
        let (_, dfz, dpi) = self.increments(fz);
        let a_star = match self.alpha_star {
            AlphaStar::Alpha => alpha,
            AlphaStar::Tan => alpha.tan(),
        };
        let lmuy_star = peak * c.lmuy;
        let lmuy_prime = match self.version {
            MfVersion::Mf52 => lmuy_star,
            _ => lmuy_star * 10.0 / (lmuy_star * 9.0 + 1.0),
        };
        let kya = self.kya(fz);
        let shy = (c.phy1 + c.phy2 * dfz) * c.lhy;
        let svy = lmuy_prime * (fz * (c.pvy1 + c.pvy2 * dfz) * c.lvy);
        let muy = lmuy_star * ((c.pdy1 + c.pdy2 * dfz) * (1.0 + c.ppy3 * dpi + c.ppy4 * dpi * dpi));
        let dy = muy * fz;
        let cy = c.pcy1 * c.lcy;
        let ay = a_star + shy;
        let sgn = if ay.re() >= 0.0 { 1.0 } else { -1.0 };
        let ey = ((c.pey1 + c.pey2 * dfz) * (1.0 - c.pey3 * sgn) * c.ley).min(1.0);
        let sgn_dy = if dy.re() >= 0.0 { 1.0 } else { -1.0 };
        let by = (dy * cy + EPSILON_Y * sgn_dy).recip() * kya;
        let bay = by * ay;
        dy * fmath::sin_c_atan(bay - (bay - fmath::atan(bay)) * ey, cy) + svy
    }

    /// `Kyα` of the formula at load `fz`: the slope at `αy = 0` (`α = −SHy`), not at `α = 0`.
    pub fn kya(&self, fz: f64) -> f64 {
        let c = &self.c;
        let (fz0, _, dpi) = self.increments(fz);
        c.pky1
            * fz0
            * (1.0 + c.ppy1 * dpi)
            * fmath::sin_f64(c.pky4 * fmath::atan_f64(fz / (c.pky2 * (1.0 + c.ppy2 * dpi) * fz0)))
            * c.lky
    }

    /// `|Dy| + |SVy|` at load `fz`, `μ = 1`: a bound of `|Fy|` reached near the peak.
    pub fn peak(&self, fz: f64) -> f64 {
        let c = &self.c;
        let (_, dfz, dpi) = self.increments(fz);
        let lp = match self.version {
            MfVersion::Mf52 => c.lmuy,
            _ => 10.0 * c.lmuy / (1.0 + 9.0 * c.lmuy),
        };
        let muy = (c.pdy1 + c.pdy2 * dfz) * (1.0 + c.ppy3 * dpi + c.ppy4 * dpi * dpi) * c.lmuy;
        (muy * fz).abs() + (fz * (c.pvy1 + c.pvy2 * dfz) * c.lvy * lp).abs()
    }

    /// `SHy` at load `fz` (where `αy = 0`).
    pub fn shy(&self, fz: f64) -> f64 {
        let (_, dfz, _) = self.increments(fz);
        (self.c.phy1 + self.c.phy2 * dfz) * self.c.lhy
    }
}

fn positive(f: &TirFile, s: &str, k: &str, v: f64) -> Result<(), TirError> {
    if v > 0.0 {
        Ok(())
    } else {
        Err(TirError::Invalid {
            line: f.entry(s, k).map(|e| e.line).unwrap_or(0),
            key: k.into(),
            value: v.to_string(),
            expected: "expected a positive number".into(),
        })
    }
}

fn version(f: &TirFile) -> Result<MfVersion, TirError> {
    if let Some(v) = f.num("MODEL", "FITTYP")? {
        return match v as i64 {
            6 | 21 | 52 if v.fract() == 0.0 => Ok(MfVersion::Mf52),
            61 if v.fract() == 0.0 => Ok(MfVersion::Mf61),
            62 if v.fract() == 0.0 => Ok(MfVersion::Mf62),
            _ => Err(TirError::Invalid {
                line: f.entry("MODEL", "FITTYP").map(|e| e.line).unwrap_or(0),
                key: "FITTYP".into(),
                value: v.to_string(),
                expected: "expected 6, 21 or 52 (MF 5.2), 61 (MF 6.1) or 62 (MF 6.2)".into(),
            }),
        };
    }
    match f.string("MODEL", "PROPERTY_FILE_FORMAT") {
        Some(s) => match s.to_ascii_uppercase().as_str() {
            "PAC2002" | "MF_05" | "MF_52" | "MF52" | "PAC_2002" => Ok(MfVersion::Mf52),
            "MF_61" | "MF61" => Ok(MfVersion::Mf61),
            "MF_62" | "MF62" => Ok(MfVersion::Mf62),
            other => Err(TirError::Invalid {
                line: f
                    .entry("MODEL", "PROPERTY_FILE_FORMAT")
                    .map(|e| e.line)
                    .unwrap_or(0),
                key: "PROPERTY_FILE_FORMAT".into(),
                value: format!("'{other}'"),
                expected:
                    "expected 'PAC2002', 'MF_05', 'MF_61' or 'MF_62' (or a FITTYP in [MODEL])"
                        .into(),
            }),
        },
        None => Err(TirError::Missing {
            section: "MODEL".into(),
            key: "FITTYP".into(),
            why: "the Magic Formula version (or PROPERTY_FILE_FORMAT)".into(),
        }),
    }
}
