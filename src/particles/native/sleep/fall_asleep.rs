//! The rules for falling asleep, at the end of a coupling step: a particle calm (still, in
//! contact, balanced, no contact near its Coulomb limit) for the hold time, whose touching
//! partners are all still or asleep, is set to rest (sleep/mod.rs).

use super::{contacts_of, coulomb_margin, partner, Contacts, Sleep, COULOMB_FRACTION};
use crate::particles::native::neighbours::SECOND;
use crate::particles::native::state::{Particles, AWAKE, DROWSY};
use crate::Vec3;

impl Sleep {
    /// At the end of a coupling step of `elapsed` seconds: book each awake particle's calm
    /// time, and put to sleep those calm for the hold time whose touching partners are all
    /// still or asleep (sleep/mod.rs).
    pub fn fall_asleep(&mut self, p: &mut Particles, c: &Contacts, gravity: Vec3, elapsed: f64) {
        let (nl, buf) = (c.nl, c.buf);
        let s = self.settings;
        let n = p.len();
        let mut calm = std::mem::take(&mut self.calm);
        calm.clear();
        calm.resize(n, 0);
        for i in 0..n {
            if p.sleep[i] != AWAKE {
                calm[i] = 1;
                continue;
            }
            let still = p.v[i].norm() < s.speed && p.omega[i].norm() * p.radius[i] < s.speed;
            let mut ok = still;
            if still || self.trace.is_some() {
                let fluid = p.drag_k[i] * (p.fluid_u[i] - p.v[i]) + p.f_ext[i];
                let net = (p.force[i] + fluid + gravity * p.mass[i]).norm();
                let (mut scale, mut touching, mut sliding) = (0.0, 0u32, false);
                let mut margin: f64 = 1.0;
                contacts_of(i, p, c, |f, ft, fn_, mu| {
                    scale += f.norm();
                    touching += 1;
                    sliding |= ft > COULOMB_FRACTION * mu * fn_;
                    margin = margin.min(coulomb_margin(ft, net, mu * fn_));
                });
                if s.near_limit_sleeps {
                    p.sleep_margin[i] = margin;
                }
                let balanced = net < s.wake_tolerance * scale;
                ok = still && touching > 0 && (!sliding || s.near_limit_sleeps) && balanced;
                if let Some(t) = &mut self.trace {
                    t.checks += 1;
                    if touching >= 3 {
                        t.in_contact += 1;
                        t.too_fast += !still as u64;
                        t.unbalanced += !balanced as u64;
                        t.near_coulomb += sliding as u64;
                        if t.margins.len() < 1_000_000 {
                            t.margins.push(margin);
                        }
                        t.calm += ok as u64;
                        if t.speeds.len() < 1_000_000 {
                            t.speeds.push(p.v[i].norm());
                        }
                    }
                }
            }
            // What a partner needs of it: to be still (its own contacts may be live).
            calm[i] = still as u8;
            p.calm_s[i] = if ok { p.calm_s[i] + elapsed } else { 0.0 };
            if let Some(t) = &mut self.trace {
                t.held += (ok && p.calm_s[i] >= s.time) as u64;
            }
        }
        for i in 0..n {
            if p.sleep[i] != AWAKE || p.calm_s[i] < s.time {
                continue;
            }
            let (a, b) = (nl.gather_start[i] as usize, nl.gather_start[i + 1] as usize);
            let partners_calm = nl.gather[a..b].iter().all(|&g| {
                let k = (g & !SECOND) as usize;
                buf.touching[k] == 0 || calm[partner(nl, g)] != 0
            });
            if !partners_calm {
                if let Some(t) = &mut self.trace {
                    t.partners_restless += 1;
                }
                continue;
            }
            p.v[i] = Vec3::zeros();
            p.omega[i] = Vec3::zeros();
            p.sleep[i] = DROWSY;
            p.sleep_fluid[i] = p.drag_k[i] * p.fluid_u[i] + p.f_ext[i];
            self.asleep += 1;
            self.counts.sleeps += 1;
            self.active_current = false;
        }
        self.calm = calm;
        if let Some(t) = &mut self.trace {
            t.report(self.asleep, &self.counts, self.listed, p, nl);
        }
    }
}
