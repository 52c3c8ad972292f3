# The classic sprinkler network (Russell & Norvig, "Artificial Intelligence: A Modern
# Approach", figure 14.12). Known answers: P(rain=true | wet_grass=true) = 0.7079,
# P(sprinkler=true | wet_grass=true) = 0.4298.
name: sprinkler
nodes:
  - name: cloudy
    states: ["true", "false"]
    cpt: [0.5, 0.5]
  - name: sprinkler
    states: ["true", "false"]
    parents: [cloudy]
    cpt:
      - [0.1, 0.9]        # cloudy=true
      - [0.5, 0.5]        # cloudy=false
  - name: rain
    states: ["true", "false"]
    parents: [cloudy]
    cpt:
      - [0.8, 0.2]
      - [0.2, 0.8]
  - name: wet_grass
    states: ["true", "false"]
    parents: [sprinkler, rain]
    cpt:
      - [[0.99, 0.01], [0.90, 0.10]]   # sprinkler=true:  rain=true, rain=false
      - [[0.90, 0.10], [0.0, 1.0]]     # sprinkler=false: rain=true, rain=false
