//! The task handler: every task's life (queued, assigned, engaged, then completed, failed or
//! cancelled) and, at every moment, who does what.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::messages::{TaskId, TaskKind};
use crate::mission::AgentId;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum TaskState {
    Queued,
    Assigned,
    Engaged,
    Completed,
    Failed,
    Cancelled,
}

impl TaskState {
    pub fn is_terminal(self) -> bool {
        matches!(
            self,
            TaskState::Completed | TaskState::Failed | TaskState::Cancelled
        )
    }

    /// The transitions a task may make.
    pub fn may_become(self, next: TaskState) -> bool {
        use TaskState::*;
        matches!(
            (self, next),
            (Queued, Assigned)
                | (Assigned, Engaged)
                | (Engaged, Completed)
                | (Engaged, Failed)
                | (Assigned, Failed)
        ) || (!self.is_terminal() && next == Cancelled)
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Task {
    pub id: TaskId,
    pub agent: AgentId,
    pub kind: TaskKind,
    pub state: TaskState,
    pub created_secs: f64,
    /// Each state with the time it was entered.
    pub history: Vec<(f64, TaskState)>,
}

#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TaskError {
    #[error("{0} does not exist")]
    Unknown(TaskId),
    #[error("{task} is {from:?} and cannot become {to:?}")]
    Transition {
        task: TaskId,
        from: TaskState,
        to: TaskState,
    },
    #[error("{task} belongs to {owner}, not {claimed}")]
    NotOwner {
        task: TaskId,
        owner: AgentId,
        claimed: AgentId,
    },
    #[error("{agent} already has {task}")]
    Busy { agent: AgentId, task: TaskId },
}

/// All tasks, and the live one of each agent.
#[derive(Debug, Clone, Default, Serialize)]
pub struct TaskHandler {
    tasks: BTreeMap<TaskId, Task>,
    live: BTreeMap<AgentId, TaskId>,
    next: u64,
}

impl TaskHandler {
    /// Creates a queued task for `agent`; an agent has at most one live task.
    pub fn queue(&mut self, now: f64, agent: &AgentId, kind: TaskKind) -> Result<TaskId, TaskError> {
        if let Some(task) = self.live.get(agent) {
            return Err(TaskError::Busy {
                agent: agent.clone(),
                task: *task,
            });
        }
        self.next += 1;
        let id = TaskId(self.next);
        self.tasks.insert(
            id,
            Task {
                id,
                agent: agent.clone(),
                kind,
                state: TaskState::Queued,
                created_secs: now,
                history: vec![(now, TaskState::Queued)],
            },
        );
        self.live.insert(agent.clone(), id);
        Ok(id)
    }

    /// Moves a task on, checking the transition and, when `claimed` is given, its owner.
    pub fn advance(
        &mut self,
        now: f64,
        id: TaskId,
        to: TaskState,
        claimed: Option<&AgentId>,
    ) -> Result<&Task, TaskError> {
        let task = self.tasks.get_mut(&id).ok_or(TaskError::Unknown(id))?;
        if let Some(claimed) = claimed
            && *claimed != task.agent
        {
            return Err(TaskError::NotOwner {
                task: id,
                owner: task.agent.clone(),
                claimed: claimed.clone(),
            });
        }
        if !task.state.may_become(to) {
            return Err(TaskError::Transition {
                task: id,
                from: task.state,
                to,
            });
        }
        task.state = to;
        task.history.push((now, to));
        if to.is_terminal() {
            self.live.remove(&task.agent);
        }
        Ok(task)
    }

    pub fn get(&self, id: TaskId) -> Option<&Task> {
        self.tasks.get(&id)
    }

    /// The agent's live task.
    pub fn live(&self, agent: &AgentId) -> Option<&Task> {
        self.live.get(agent).and_then(|id| self.tasks.get(id))
    }

    /// Every live task, by agent: who does what now.
    pub fn live_tasks(&self) -> impl Iterator<Item = &Task> {
        self.live.values().filter_map(|id| self.tasks.get(id))
    }

    pub fn all(&self) -> impl Iterator<Item = &Task> {
        self.tasks.values()
    }

    pub fn count(&self, state: TaskState) -> usize {
        self.tasks.values().filter(|t| t.state == state).count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec2;

    fn home() -> TaskKind {
        TaskKind::ReturnHome {
            position_m: DVec2::ZERO,
            corridor_m: None,
            discard: false,
        }
    }

    #[test]
    fn a_task_goes_queued_assigned_engaged_completed() {
        let mut h = TaskHandler::default();
        let a = AgentId::new("uav1");
        let id = h.queue(0.0, &a, home()).unwrap();
        assert_eq!(h.live(&a).map(|t| t.id), Some(id));
        h.advance(1.0, id, TaskState::Assigned, None).unwrap();
        h.advance(2.0, id, TaskState::Engaged, Some(&a)).unwrap();
        h.advance(3.0, id, TaskState::Completed, Some(&a)).unwrap();
        assert!(h.live(&a).is_none());
        let states: Vec<TaskState> = h.get(id).unwrap().history.iter().map(|(_, s)| *s).collect();
        assert_eq!(
            states,
            [
                TaskState::Queued,
                TaskState::Assigned,
                TaskState::Engaged,
                TaskState::Completed
            ]
        );
    }

    #[test]
    fn illegal_transitions_and_owners_are_refused() {
        let mut h = TaskHandler::default();
        let a = AgentId::new("uav1");
        let id = h.queue(0.0, &a, home()).unwrap();
        assert!(matches!(
            h.advance(1.0, id, TaskState::Completed, None),
            Err(TaskError::Transition { .. })
        ));
        h.advance(1.0, id, TaskState::Assigned, None).unwrap();
        let b = AgentId::new("uav2");
        assert!(matches!(
            h.advance(1.0, id, TaskState::Engaged, Some(&b)),
            Err(TaskError::NotOwner { .. })
        ));
        assert!(matches!(h.queue(1.0, &a, home()), Err(TaskError::Busy { .. })));
        h.advance(2.0, id, TaskState::Cancelled, None).unwrap();
        assert!(matches!(
            h.advance(3.0, id, TaskState::Cancelled, None),
            Err(TaskError::Transition { .. })
        ));
        assert!(
            h.queue(3.0, &a, home()).is_ok(),
            "a cancelled task frees the agent"
        );
    }
}
