# core/amn
