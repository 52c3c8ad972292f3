# evidence rows for tracker.yaml, one per tick: NODE: STATE is hard, NODE: [p, q] soft
- {seen: "yes"}
- {seen: [0.2, 0.9]}
- {}
- {seen: "no"}
