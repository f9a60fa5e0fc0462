myodem_add_test(test_laws SOURCES test_laws.cc LABELS plugins)
myodem_add_test(test_contacts SOURCES test_contacts.cc LABELS plugins)
myodem_add_test(test_bond_spring SOURCES test_bond_spring.cc LABELS plugins)
myodem_add_test(test_pennate_mtc SOURCES test_pennate_mtc.cc LABELS plugins)
