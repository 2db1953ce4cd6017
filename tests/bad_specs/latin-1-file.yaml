name: café
description: résumé
