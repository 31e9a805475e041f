//! Changes to a car by name, each checked with one message for every client: the command
//! line's `--speed`/`--mu`, the Python package and the explorer's sliders all go through
//! [`Adjust::apply`], so a value is accepted or refused the same way, with the same words.

use crate::Car;

/// A rejected change: the field's name and what is wrong with its value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field} {message}")]
pub struct AdjustError {
    /// The field, as named in [`Adjust`] (`speed`, `tyre_peak`).
    pub field: &'static str,
    /// The value and what was expected (`200: expected a speed in (0, 150] m/s`).
    pub message: String,
}

/// Changes to a car; `None` leaves a field as it is.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct Adjust {
    /// Forward speed `V` \[m/s\], in (0, 150].
    pub speed: Option<f64>,
    /// Friction scale, in (0, 10]: multiplies the car's own `μ` (the car file's), as the
    /// command line's `--mu` does.
    pub mu: Option<f64>,
    /// Mass \[kg\], in (10, 10⁵].
    pub mass: Option<f64>,
    /// Yaw moment of inertia [kg m²], in (1, 10⁶].
    pub yaw_inertia: Option<f64>,
    /// Distance from the centre of gravity to the front axle \[m\], in (0, l): the wheelbase
    /// `l = a_f + a_r` is kept, so the centre of gravity moves and `a_r = l − a_f`.
    pub a_f: Option<f64>,
    /// Peak-force scale of both axles' tyres, in (0, 5] (see
    /// [`AxleTyre::scaled`](skidpad_tyre::AxleTyre::scaled)).
    pub tyre_peak: Option<f64>,
    /// Cornering-stiffness scale of both axles' tyres, in (0, 5].
    pub tyre_stiffness: Option<f64>,
}

fn check(
    field: &'static str,
    v: f64,
    lo_open: f64,
    hi: f64,
    what: &str,
) -> Result<f64, AdjustError> {
    if v.is_finite() && v > lo_open && v <= hi {
        Ok(v)
    } else {
        Err(AdjustError {
            field,
            message: format!("{}: expected {what}", skidpad_core::validate::short(v)),
        })
    }
}

impl Adjust {
    /// Applies the changes to `car`, each checked; on an error `car` is unchanged.
    pub fn apply(&self, car: &mut Car) -> Result<(), AdjustError> {
        let mut c = *car;
        if let Some(v) = self.speed {
            c.vehicle.speed = check("speed", v, 0.0, 150.0, "a speed in (0, 150] m/s")?;
        }
        if let Some(m) = self.mu {
            c.mu *= check("mu", m, 0.0, 10.0, "a friction scale in (0, 10]")?;
        }
        if let Some(m) = self.mass {
            // Plausible bounds: a car (or a small robot car) to a truck.
            c.vehicle.mass = check("mass", m, 10.0, 1e5, "a mass in (10, 100000] kg")?;
        }
        if let Some(j) = self.yaw_inertia {
            c.vehicle.yaw_inertia = check(
                "yaw_inertia",
                j,
                1.0,
                1e6,
                "a yaw moment of inertia in (1, 1000000] kg m²",
            )?;
        }
        if let Some(a) = self.a_f {
            let l = c.vehicle.wheelbase();
            let what = format!("a distance in (0, {l}) m, inside the wheelbase");
            let a = check("a_f", a, 0.0, l, &what)?;
            if a >= l {
                return Err(AdjustError {
                    field: "a_f",
                    message: format!("{}: expected {what}", skidpad_core::validate::short(a)),
                });
            }
            c.vehicle.a_f = a;
            c.vehicle.a_r = l - a;
        }
        let peak = self
            .tyre_peak
            .map(|p| check("tyre_peak", p, 0.0, 5.0, "a peak-force scale in (0, 5]"))
            .transpose()?;
        let stiff = self
            .tyre_stiffness
            .map(|k| {
                check(
                    "tyre_stiffness",
                    k,
                    0.0,
                    5.0,
                    "a cornering-stiffness scale in (0, 5]",
                )
            })
            .transpose()?;
        if peak.is_some() || stiff.is_some() {
            let (p, k) = (peak.unwrap_or(1.0), stiff.unwrap_or(1.0));
            c.tyres.front = c.tyres.front.scaled(p, k);
            c.tyres.rear = c.tyres.rear.scaled(p, k);
        }
        *car = c;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Road;

    #[test]
    fn each_field_acts_and_bad_values_name_the_field() {
        let base = Car::paper(Road::Low);
        let mut c = base;
        Adjust {
            speed: Some(25.0),
            mu: Some(0.5),
            a_f: Some(1.0),
            ..Default::default()
        }
        .apply(&mut c)
        .unwrap();
        assert_eq!(c.vehicle.speed, 25.0);
        assert_eq!(c.mu, 0.5 * base.mu);
        assert_eq!((c.vehicle.a_f, c.vehicle.a_r), (1.0, 1.5));
        let mut c = base;
        let e = Adjust {
            speed: Some(200.0),
            ..Default::default()
        }
        .apply(&mut c)
        .unwrap_err();
        assert_eq!(e.to_string(), "speed 200: expected a speed in (0, 150] m/s");
        assert_eq!(c, base);
        let e = Adjust {
            a_f: Some(2.5),
            ..Default::default()
        }
        .apply(&mut c)
        .unwrap_err();
        assert_eq!(e.field, "a_f");
        let e = Adjust {
            tyre_peak: Some(f64::NAN),
            ..Default::default()
        }
        .apply(&mut c)
        .unwrap_err();
        assert_eq!(e.field, "tyre_peak");
    }

    #[test]
    fn tyre_scales_act_on_peak_and_stiffness_independently() {
        // Closed forms of the paper's formula: peak force μD, cornering stiffness μBCD.
        let base = Car::paper(Road::High);
        let mut c = base;
        Adjust {
            tyre_peak: Some(0.8),
            tyre_stiffness: Some(1.25),
            ..Default::default()
        }
        .apply(&mut c)
        .unwrap();
        let (f0, f1) = (base.front_stiffness(), c.front_stiffness());
        assert!((f1 / f0 - 1.25).abs() < 1e-14, "{}", f1 / f0);
        let (p0, p1) = (base.peak_forces(), c.peak_forces());
        assert!((p1.0 / p0.0 - 0.8).abs() < 1e-14 && (p1.1 / p0.1 - 0.8).abs() < 1e-14);
    }
}
