# percept: the reference client and local tools
