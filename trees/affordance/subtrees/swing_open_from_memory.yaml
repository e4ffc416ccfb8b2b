# Open a hinged part (a cabinet or microwave door) from the affordance memory past 60 deg:
# pulled the way the retrieved demonstration of ``task`` says to 35 deg (open_from_memory,
# which lets go and goes home), then pushed on from behind its leaf to ``swing`` deg
# (../../subtrees/push_open.yaml).  A pedestal arm pulling all the way runs out of reach as
# the handle comes toward it.
subtree: swing_open_from_memory
params: [task, what, swing]
tree:
  sequence:
    name: pull from memory, then push
    children:
      - include:
          file: open_from_memory.yaml
          params: {task: task, what: what, slide: 0.30, swing: 35}
      - include:
          file: ../../subtrees/push_open.yaml
          params: {start: home, swing: swing, what: what}
