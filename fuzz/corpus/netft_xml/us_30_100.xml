<?xml version="1.0"?>
<!-- An example netftapi2.xml for the loopback simulator (netft_monitor --sim-xml): the elements
     the client reads, for an ATI Gamma US-30-100 configured in lbf and lbf-in (ratings from
     shared/data/sensors/ati_gamma.csv; the counts per unit and the RDT rate are example values,
     not read from a device). A real sensor serves its own page at /netftapi2.xml. -->
<netft>
<setcfgsel>0</setcfgsel>
<cfgnam>Gamma US-30-100 example</cfgnam>
<cfgcpf>1000000</cfgcpf>
<cfgcpt>1000000</cfgcpt>
<scfgfu>lbf</scfgfu>
<scfgtu>lbf-in</scfgtu>
<cfgmr>30;30;100;100;100;100</cfgmr>
<comrdtrate>1000</comrdtrate>
<runstat>0x00000000</runstat>
</netft>
