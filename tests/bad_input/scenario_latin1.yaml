# café in Latin-1
name: café
