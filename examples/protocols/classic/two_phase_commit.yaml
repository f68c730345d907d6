# yaml-language-server: $schema=../../../fsmspec/lang/protocol.schema.json
protocol: two_phase_commit
description: >-
  Two-phase commit: the coordinator (the vehicle whose attribute role is coordinator, set by
  the topology: star_coordinator.yaml) asks every neighbour to prepare, commits when all vote
  yes and aborts at the first no; a participant that voted yes waits for the decision.
attributes:
  role: {type: enum, values: [participant, coordinator], default: participant}
signals: [prepare, yes, no, commit, abort]
channels:
  radio: {kind: fifo, capacity: 2}
templates:
  tpc:
    variables:
      votes: {type: int, min: 0, max: 8}
    states:
      Start: {initial: true}
      Collect: {description: 'coordinator: waiting for the votes'}
      Idle: {description: 'participant: waiting for prepare'}
      Ready: {description: 'participant: voted yes, waiting for the decision'}
      Committed: {end: true, progress: true}
      Aborted: {end: true, progress: true}
    transitions:
      - {from: Start, to: Collect, guard: "role == coordinator", do: [{send: prepare, to: all}]}
      - {from: Start, to: Idle, guard: "role == participant"}
      # coordinator
      - {from: Collect, to: Collect, on: {receive: yes}, guard: "votes + 1 < degree",
         do: [{set: {votes: votes + 1}}]}
      - {from: Collect, to: Committed, on: {receive: yes}, guard: "votes + 1 == degree",
         do: [{send: commit, to: all}]}
      - {from: Collect, to: Aborted, on: {receive: no}, do: [{send: abort, to: all}]}
      - {from: Aborted, to: Aborted, on: {receive: yes}, guard: "role == coordinator"}
      - {from: Aborted, to: Aborted, on: {receive: no}, guard: "role == coordinator"}
      # participant: either vote
      - {from: Idle, to: Ready, on: {receive: prepare}, do: [{send: yes, to: sender}]}
      - {from: Idle, to: Aborted, on: {receive: prepare}, do: [{send: no, to: sender}]}
      - {from: Ready, to: Committed, on: {receive: commit}}
      - {from: Ready, to: Aborted, on: {receive: abort}}
      - {from: Aborted, to: Aborted, on: {receive: abort}, guard: "role == participant"}
invariants:
  atomic: "all(not (tpc(i) == Committed and tpc(j) == Aborted) for i in vehicles for j in vehicles)"
