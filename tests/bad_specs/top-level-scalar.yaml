braun2018-pnsa
