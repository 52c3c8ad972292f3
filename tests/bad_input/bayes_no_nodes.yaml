# no nodes at all
name: empty
nodes: []
