//! One continuum step of each coupling: `particles-first`, `reflux` and `implicit-reflux`.

use super::Hybrid;
use ar_core::{Conserved, ContinuumMethod, Edge, ParticleMethod, Side};
use rand::Rng;

impl<P: ParticleMethod, C: ContinuumMethod<Q = P::Q>> Hybrid<P, C> {
    pub(super) fn step_particles_first<R: Rng + ?Sized>(&mut self, rp: &mut R, rc: &mut R) {
        let (gl, gr) = self.edge_states();
        let (to_left, to_right) = self.particle_step(gl, gr, rp);
        let (el, er) = (self.outer_edge(0), self.outer_edge(1));
        if self.ring {
            // One block from the particle block's right end around to its left end.
            if let Some(c) = self.right.as_mut() {
                c.step(Edge::Transfer(to_right), Edge::Transfer(to_left), rc);
                self.books.add_reacted(c.reacted());
            }
            return;
        }
        if let Some(c) = self.left.as_mut() {
            let (jl, _) = c.step(el, Edge::Transfer(to_left), rc);
            self.books.add_left(jl);
            self.books.add_reacted(c.reacted());
        }
        if let Some(c) = self.right.as_mut() {
            let (_, jr) = c.step(Edge::Transfer(to_right), er, rc);
            self.books.add_right(jr);
            self.books.add_reacted(c.reacted());
        }
    }

    pub(super) fn step_reflux<R: Rng + ?Sized>(&mut self, rp: &mut R, rc: &mut R) {
        let p = self.particles.as_ref().expect("hybrid has particles");
        let (ghost_l, ghost_r) = (p.end_state(Side::Left), p.end_state(Side::Right));
        let (old_l, old_r) = self.edge_states();
        let [bl, br] = self.boundary;
        let (el, er) = (self.outer_edge(0), self.outer_edge(1));
        for r in &mut self.registers {
            r.reset();
        }
        // 1. Provisional continuum steps, the particle cells next to the interfaces as
        //    ghosts; the registers hold the continuum's own transfers into its blocks
        //    (register 0 at the particle block's left end, 1 at its right end).
        if self.ring {
            if let Some(c) = self.right.as_mut() {
                let (jl, jr) = c.step(Edge::Density(ghost_r), Edge::Density(ghost_l), rc);
                self.books.add_reacted(c.reacted());
                self.registers[1].add_continuum(jl);
                self.registers[0].add_continuum(jr);
            }
        } else {
            if let Some(c) = self.left.as_mut() {
                let (jl, jr) = c.step(el, Edge::Density(ghost_l), rc);
                self.books.add_left(jl);
                self.books.add_reacted(c.reacted());
                self.registers[0].add_continuum(jr);
            }
            if let Some(c) = self.right.as_mut() {
                let (jl, jr) = c.step(Edge::Density(ghost_r), er, rc);
                self.books.add_right(jr);
                self.books.add_reacted(c.reacted());
                self.registers[1].add_continuum(jl);
            }
        }
        let (prov_l, prov_r) = self.edge_states();
        // 2. Particle substeps, handshakes interpolated linearly in time (an outer
        //    reservoir is passed as it is, not through the interpolation).
        let k = self.substeps as f64;
        let (has_l, has_r) = self.interfaces();
        for s in 0..self.substeps {
            let t = s as f64 / k;
            let gl = if has_l {
                P::Q::lerp(old_l, prov_l, t)
            } else {
                bl
            };
            let gr = if has_r {
                P::Q::lerp(old_r, prov_r, t)
            } else {
                br
            };
            let (to_left, to_right) = self.particle_step(gl, gr, rp);
            self.registers[0].add_particles(to_left);
            self.registers[1].add_particles(to_right);
        }
        // 3. Reflux: replace the continuum's interface transfer by the particles'.
        let before = if self.ring {
            &mut self.right
        } else {
            &mut self.left
        };
        if let Some(c) = before.as_mut() {
            c.add(c.cells() - 1, self.registers[0].correction());
        }
        if let Some(c) = self.right.as_mut() {
            c.add(0, self.registers[1].correction());
        }
    }
}

impl<P: ParticleMethod, C: ContinuumMethod<Q = P::Q>> Hybrid<P, C> {
    /// `implicit-reflux` (docs/refluxing.md, docs/algorithms.md): one continuum step with the
    /// interface closed (`Edge::Transfer` of nothing: no Fick flux, no noise there), `K`
    /// particle substeps whose handshake `s` is the continuum interface cell interpolated to
    /// `s/K` between its old and new states and shifted by the particle transfer so far at
    /// the continuum's own response to it, then the summed transfer given to the continuum
    /// through its implicit operator ([`ContinuumMethod::amend_transfer`]), which books any
    /// change it makes at the block's outer face.
    pub(super) fn step_implicit_reflux<R: Rng + ?Sized>(&mut self, rp: &mut R, rc: &mut R) {
        let (old_l, old_r) = self.edge_states();
        let [bl, br] = self.boundary;
        let (el, er) = (self.outer_edge(0), self.outer_edge(1));
        let none = Edge::Transfer(P::Q::default());
        for r in &mut self.registers {
            r.reset();
        }
        // 1. The continuum step with the interfaces closed.
        if let Some(c) = self.left.as_mut() {
            let (jl, _) = c.step(el, none, rc);
            self.books.add_left(jl);
            self.books.add_reacted(c.reacted());
        }
        if let Some(c) = self.right.as_mut() {
            let (_, jr) = c.step(none, er, rc);
            self.books.add_right(jr);
            self.books.add_reacted(c.reacted());
        }
        let (new_l, new_r) = self.edge_states();
        let resp_l = self
            .left
            .as_ref()
            .map_or(0.0, |c| c.transfer_response(Side::Right));
        let resp_r = self
            .right
            .as_ref()
            .map_or(0.0, |c| c.transfer_response(Side::Left));
        // 2. Particle substeps against the interpolated, transfer-shifted handshakes.
        let k = self.substeps as f64;
        let (has_l, has_r) = (self.left.is_some(), self.right.is_some());
        for s in 0..self.substeps {
            let t = s as f64 / k;
            let gl = if has_l {
                let so_far = self.registers[0].particle_transfer();
                P::Q::shift(P::Q::lerp(old_l, new_l, t), so_far, resp_l)
            } else {
                bl
            };
            let gr = if has_r {
                let so_far = self.registers[1].particle_transfer();
                P::Q::shift(P::Q::lerp(old_r, new_r, t), so_far, resp_r)
            } else {
                br
            };
            let (to_left, to_right) = self.particle_step(gl, gr, rp);
            self.registers[0].add_particles(to_left);
            self.registers[1].add_particles(to_right);
        }
        // 3. The transfer through the continuum's implicit operator.
        if let Some(c) = self.left.as_mut() {
            let far = c.amend_transfer(Side::Right, self.registers[0].particle_transfer());
            self.books.add_left(far);
        }
        if let Some(c) = self.right.as_mut() {
            let far = c.amend_transfer(Side::Left, self.registers[1].particle_transfer());
            self.books.add_right(far);
        }
    }
}
