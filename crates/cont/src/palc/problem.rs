//! The problem, the events of a run and the observer that receives them.

use crate::branch::{Point, SpecialPoint, StopReason};
use skidpad_core::System;

/// A continuation problem: a system, its full parameter vector and the index of the free one.
#[derive(Debug, Clone)]
pub struct Problem<M> {
    /// The vector field.
    pub system: M,
    /// All parameter values; the free one holds the start value.
    pub params: Vec<f64>,
    /// Index of the free parameter.
    pub free: usize,
}

impl<M: System> Problem<M> {
    /// A problem with parameter `free` free, starting at `params[free]`.
    pub fn new(system: M, params: Vec<f64>, free: usize) -> Self {
        Self {
            system,
            params,
            free,
        }
    }
}

/// Events reported to an [`Observer`].
#[derive(Debug)]
pub enum Event<'e> {
    /// A point was accepted.
    Point(&'e Point),
    /// A step was rejected; the new step size is given.
    Rejected {
        /// New step size.
        ds: f64,
    },
    /// A special point was located.
    Special(&'e SpecialPoint),
    /// A direction stopped.
    Stopped(&'e StopReason),
}

/// What an observer wants after an event.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Flow {
    /// Go on.
    #[default]
    Continue,
    /// Stop this direction after the current point ([`StopReason::Observer`]).
    Stop,
}

/// Receives progress events (for logging or progress bars) and can stop a run.
pub trait Observer {
    /// Called for each event; [`Flow::Stop`] after a point or special point ends the direction.
    fn observe(&mut self, event: Event<'_>) -> Flow;
}

/// An observer that ignores everything.
#[derive(Debug, Default, Clone, Copy)]
pub struct NoObserver;
impl Observer for NoObserver {
    fn observe(&mut self, _event: Event<'_>) -> Flow {
        Flow::Continue
    }
}

/// Result of one [`crate::Palc::next_point`] call.
#[derive(Debug)]
pub enum Step {
    /// New points (special points located in the step first, then the new regular point).
    Accepted,
    /// The step was rejected and will be retried with a smaller step.
    Rejected,
    /// The direction is finished.
    Stopped(StopReason),
}
