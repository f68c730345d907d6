# Acoustic link request whose answer waits for a ranging cycle: a verdict that depends on time.
#
# The lower id of each link asks for the link and waits 10 s for the answer, then gives up. The
# higher id must finish its acoustic ranging cycle (2 to 6 s after the request arrived) before it
# can answer; once it has answered it waits for the data, with no timer of its own. Untimed, the
# requester's timer may expire at any moment, also before the answer: the requester gives up and
# the responder waits for data forever (a deadlock). With discrete time (tick 1 s) the answer
# comes within 6 s, before the 10 s timer: the check holds. Shorten the timer to 5 s and discrete
# time finds the deadlock too (docs/language.md, section "Time").
protocol: ranging
description: Link request answered after a 2-6 s ranging cycle; the requester waits 10 s.
time: {tick: 1}
signals: [req, ack, data]
inputs: [{name: ranged, delay: [2, 6]}]
channels:
  acoustic: {kind: fifo, capacity: 1}
templates:
  link:
    per: link
    states:
      Idle: {initial: true}
      Wait: {timeout: 10, description: 'link requested, waiting for the answer'}
      Linked: {description: 'the answer came, send the data'}
      GaveUp: {end: true, description: no answer in time}
      Sent: {end: true, progress: true}
      Listen: {description: waiting for a request}
      Ranging: {description: 'request heard, finishing the ranging cycle'}
      Answered: {description: 'answer sent, waiting for the data'}
      Done: {end: true, progress: true}
    transitions:
      # requester: the lower id of the link
      - {from: Idle, to: Wait, guard: self < peer, do: [{send: req}]}
      - {from: Wait, to: Linked, on: {receive: ack}}
      - {from: Wait, to: GaveUp, on: timeout}
      - {from: Linked, to: Sent, do: [{send: data}]}
      # responder: the higher id
      - {from: Idle, to: Listen, guard: self > peer}
      - {from: Listen, to: Ranging, on: {receive: req}}
      - {from: Ranging, to: Answered, on: {input: ranged}, do: [{send: ack}]}
      - {from: Answered, to: Done, on: {receive: data}}
