<!-- A second held-out scene, in Mitsuba 0.6 syntax as a point-cloud renderer writes it
     (camelCase names, toWorld, farClip/nearClip, ldsampler, a lookat inside a transform with a
     scale): coloured diffuse spheres on a white roughplastic floor, under a large spherical
     light with no BSDF and a constant sky. Written for no test in particular; its first
     comparison against Mitsuba 3 found two conventions Caustica had wrong (a light without a
     BSDF must reflect nothing, and roughplastic's coating must be tabulated for the rough
     interface: together +5.5 %), and that the photon mapper lost light on objects smaller than
     its lookup radius. README.md says how to make its reference. -->
<scene version="0.6.0">
    <integrator type="path">
        <integer name="maxDepth" value="-1"/>
    </integrator>
    <sensor type="perspective">
        <float name="farClip" value="100"/>
        <float name="nearClip" value="0.1"/>
        <transform name="toWorld">
            <lookat origin="2,2,2.3" target="0,0,0" up="0,0,1"/>
        </transform>
        <float name="fov" value="25"/>
        <sampler type="ldsampler">
            <integer name="sampleCount" value="64"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="320"/>
            <integer name="height" value="180"/>
            <rfilter type="gaussian"/>
        </film>
    </sensor>

    <bsdf type="roughplastic" id="surfaceMaterial">
        <string name="distribution" value="ggx"/>
        <float name="alpha" value="0.05"/>
        <float name="intIOR" value="1.46"/>
        <rgb name="diffuseReflectance" value="1,1,1"/>
    </bsdf>

    <shape type="sphere"><float name="radius" value="0.034"/><transform name="toWorld"><translate x="-0.247" y="-0.489" z="0.121"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.54,0.37,0.06"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.033"/><transform name="toWorld"><translate x="0.01" y="-0.648" z="0.04"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.09,0.42,0.83"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.077"/><transform name="toWorld"><translate x="-0.527" y="-0.387" z="0.112"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.58,0.4,0.98"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.037"/><transform name="toWorld"><translate x="-0.635" y="0.502" z="-0.013"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.12,0.31,0.82"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.049"/><transform name="toWorld"><translate x="-0.447" y="0.114" z="0.116"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.55,0.06,0.06"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.046"/><transform name="toWorld"><translate x="-0.412" y="0.253" z="0.038"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.59,0.45,0.3"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.059"/><transform name="toWorld"><translate x="0.412" y="0.279" z="-0.03"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.53,0.88,0.73"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.051"/><transform name="toWorld"><translate x="-0.297" y="0.672" z="-0.076"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.76,0.15,0.49"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.059"/><transform name="toWorld"><translate x="-0.645" y="0.236" z="0.163"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.88,0.31,0.7"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.072"/><transform name="toWorld"><translate x="0.132" y="0.112" z="0.049"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.94,0.47,0.66"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.08"/><transform name="toWorld"><translate x="-0.615" y="0.282" z="0.119"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.82,0.28,0.39"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.038"/><transform name="toWorld"><translate x="0.236" y="-0.668" z="0.051"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.12,0.06,0.77"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.074"/><transform name="toWorld"><translate x="-0.519" y="-0.353" z="0.025"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.08,0.45,0.55"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.044"/><transform name="toWorld"><translate x="0.537" y="0.447" z="0.2"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.42,0.36,0.88"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.042"/><transform name="toWorld"><translate x="0.641" y="-0.489" z="-0.055"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.23,0.48,0.59"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.048"/><transform name="toWorld"><translate x="-0.332" y="-0.694" z="0.035"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.57,0.95,0.69"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.033"/><transform name="toWorld"><translate x="0.022" y="0.165" z="0.13"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.9,0.78,0.87"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.035"/><transform name="toWorld"><translate x="0.417" y="-0.151" z="0.028"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.63,0.06,0.07"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.033"/><transform name="toWorld"><translate x="-0.408" y="-0.473" z="0.006"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.0,0.15,0.1"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.061"/><transform name="toWorld"><translate x="-0.191" y="-0.664" z="0.204"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.15,0.25,0.35"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.08"/><transform name="toWorld"><translate x="-0.19" y="-0.528" z="0.194"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.47,0.48,0.09"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.071"/><transform name="toWorld"><translate x="-0.557" y="-0.22" z="-0.022"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.16,0.02,0.95"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.031"/><transform name="toWorld"><translate x="0.04" y="-0.495" z="0.081"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.53,0.98,0.86"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.038"/><transform name="toWorld"><translate x="0.275" y="-0.334" z="0.016"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.77,0.53,0.78"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.079"/><transform name="toWorld"><translate x="-0.238" y="-0.388" z="0.18"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.85,0.81,0.82"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.048"/><transform name="toWorld"><translate x="0.336" y="-0.383" z="0.072"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.03,0.03,0.28"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.052"/><transform name="toWorld"><translate x="-0.337" y="0.27" z="0.234"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.94,0.99,0.96"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.04"/><transform name="toWorld"><translate x="-0.19" y="-0.391" z="-0.036"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.2,0.62,0.9"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.07"/><transform name="toWorld"><translate x="0.477" y="-0.029" z="0.122"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.08,0.66,0.91"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.039"/><transform name="toWorld"><translate x="0.395" y="0.35" z="0.057"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.79,0.33,0.8"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.077"/><transform name="toWorld"><translate x="0.66" y="-0.146" z="0.029"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.72,0.17,0.13"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.037"/><transform name="toWorld"><translate x="-0.488" y="0.567" z="0.178"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.83,0.98,0.66"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.031"/><transform name="toWorld"><translate x="-0.209" y="0.068" z="-0.072"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.97,0.65,0.53"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.071"/><transform name="toWorld"><translate x="0.607" y="-0.093" z="0.203"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.21,0.25,0.29"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.051"/><transform name="toWorld"><translate x="-0.363" y="0.121" z="-0.024"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.13,0.91,0.35"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.051"/><transform name="toWorld"><translate x="-0.059" y="0.117" z="0.215"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.92,0.5,0.53"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.039"/><transform name="toWorld"><translate x="0.033" y="-0.674" z="0.043"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.0,0.8,0.17"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.046"/><transform name="toWorld"><translate x="-0.037" y="0.315" z="0.086"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.52,0.56,0.78"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.044"/><transform name="toWorld"><translate x="-0.551" y="0.084" z="-0.028"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.77,0.51,0.56"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.061"/><transform name="toWorld"><translate x="0.364" y="0.577" z="0.044"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.51,0.51,0.69"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.077"/><transform name="toWorld"><translate x="-0.067" y="0.047" z="0.057"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.7,0.88,0.94"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.072"/><transform name="toWorld"><translate x="-0.337" y="0.083" z="0.229"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.14,0.12,0.44"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.063"/><transform name="toWorld"><translate x="-0.598" y="-0.363" z="-0.093"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.78,0.9,0.15"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.074"/><transform name="toWorld"><translate x="0.303" y="0.224" z="-0.067"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.97,0.22,0.95"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.072"/><transform name="toWorld"><translate x="-0.142" y="-0.018" z="0.246"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.16,0.43,0.52"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.066"/><transform name="toWorld"><translate x="-0.225" y="-0.426" z="-0.002"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.02,0.55,0.44"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.056"/><transform name="toWorld"><translate x="-0.675" y="-0.236" z="0.111"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.06,0.99,0.79"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.032"/><transform name="toWorld"><translate x="0.66" y="-0.553" z="-0.022"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.78,0.27,0.13"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.043"/><transform name="toWorld"><translate x="-0.109" y="0.576" z="0.183"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.15,0.92,0.57"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.064"/><transform name="toWorld"><translate x="0.281" y="-0.575" z="-0.099"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.43,0.07,0.94"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.073"/><transform name="toWorld"><translate x="0.188" y="0.422" z="-0.089"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.07,0.86,0.45"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.043"/><transform name="toWorld"><translate x="-0.225" y="0.074" z="0.223"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.13,0.53,0.24"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.04"/><transform name="toWorld"><translate x="-0.547" y="-0.474" z="-0.101"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.31,0.31,0.76"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.047"/><transform name="toWorld"><translate x="-0.294" y="0.0" z="-0.054"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.02,0.25,0.02"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.054"/><transform name="toWorld"><translate x="0.326" y="0.071" z="-0.05"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.93,0.11,0.82"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.05"/><transform name="toWorld"><translate x="-0.095" y="-0.007" z="0.189"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.51,0.69,0.98"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.062"/><transform name="toWorld"><translate x="-0.22" y="0.465" z="0.141"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.4,0.35,0.05"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.043"/><transform name="toWorld"><translate x="-0.518" y="-0.601" z="0.154"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.16,0.08,0.84"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.042"/><transform name="toWorld"><translate x="0.519" y="0.239" z="-0.016"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.29,0.46,0.16"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.079"/><transform name="toWorld"><translate x="-0.076" y="-0.331" z="0.236"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.55,0.24,0.97"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.049"/><transform name="toWorld"><translate x="-0.267" y="-0.201" z="-0.12"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.47,0.5,0.2"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.034"/><transform name="toWorld"><translate x="0.007" y="-0.693" z="-0.022"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.4,0.04,0.02"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.056"/><transform name="toWorld"><translate x="-0.274" y="-0.374" z="0.097"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.75,0.66,0.72"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.079"/><transform name="toWorld"><translate x="0.531" y="-0.155" z="0.001"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.15,0.72,0.64"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.061"/><transform name="toWorld"><translate x="-0.639" y="0.469" z="0.21"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.73,0.81,0.14"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.07"/><transform name="toWorld"><translate x="0.033" y="0.006" z="0.189"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.83,0.58,0.89"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.032"/><transform name="toWorld"><translate x="0.256" y="0.271" z="-0.035"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.13,0.36,0.1"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.061"/><transform name="toWorld"><translate x="0.47" y="0.082" z="0.112"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.68,0.49,0.0"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.057"/><transform name="toWorld"><translate x="0.417" y="0.348" z="0.066"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.66,0.07,0.74"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.066"/><transform name="toWorld"><translate x="-0.347" y="-0.596" z="-0.022"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.21,0.74,0.98"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.064"/><transform name="toWorld"><translate x="-0.008" y="-0.164" z="0.057"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.77,0.62,0.64"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.067"/><transform name="toWorld"><translate x="-0.592" y="-0.494" z="-0.026"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.3,0.57,0.01"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.065"/><transform name="toWorld"><translate x="-0.615" y="-0.324" z="0.129"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.68,0.29,0.52"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.075"/><transform name="toWorld"><translate x="-0.049" y="-0.047" z="-0.076"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.2,0.98,0.94"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.078"/><transform name="toWorld"><translate x="-0.675" y="-0.057" z="0.183"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.45,0.27,0.21"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.037"/><transform name="toWorld"><translate x="0.624" y="-0.405" z="0.095"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.52,0.95,0.13"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.065"/><transform name="toWorld"><translate x="0.448" y="0.012" z="0.208"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.23,0.9,0.49"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.053"/><transform name="toWorld"><translate x="-0.665" y="-0.695" z="0.062"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.3,0.14,0.34"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.068"/><transform name="toWorld"><translate x="-0.257" y="0.476" z="-0.119"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.84,0.12,0.93"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.049"/><transform name="toWorld"><translate x="0.298" y="0.562" z="-0.013"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.39,1.0,0.59"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.032"/><transform name="toWorld"><translate x="-0.195" y="-0.101" z="-0.018"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.1,0.83,0.29"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.056"/><transform name="toWorld"><translate x="0.61" y="-0.351" z="-0.022"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.19,0.37,0.96"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.076"/><transform name="toWorld"><translate x="0.538" y="0.437" z="0.113"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.94,0.55,0.72"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.068"/><transform name="toWorld"><translate x="-0.631" y="0.325" z="0.047"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.64,0.29,0.05"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.047"/><transform name="toWorld"><translate x="0.597" y="-0.522" z="0.055"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.3,0.74,0.98"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.058"/><transform name="toWorld"><translate x="-0.336" y="0.218" z="-0.009"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.39,0.17,0.16"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.041"/><transform name="toWorld"><translate x="-0.409" y="0.568" z="0.064"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.91,1.0,0.45"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.047"/><transform name="toWorld"><translate x="-0.505" y="-0.431" z="-0.086"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.09,0.24,0.26"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.051"/><transform name="toWorld"><translate x="0.097" y="0.542" z="0.157"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.41,0.52,0.38"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.078"/><transform name="toWorld"><translate x="-0.227" y="-0.613" z="-0.017"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.13,0.5,0.63"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.042"/><transform name="toWorld"><translate x="0.508" y="-0.398" z="-0.02"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.4,0.45,0.95"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.032"/><transform name="toWorld"><translate x="0.488" y="0.522" z="-0.112"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.71,0.9,0.47"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.076"/><transform name="toWorld"><translate x="0.122" y="-0.7" z="0.025"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.83,0.86,0.97"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.056"/><transform name="toWorld"><translate x="-0.352" y="-0.547" z="-0.063"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.68,0.94,0.72"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.058"/><transform name="toWorld"><translate x="0.206" y="0.371" z="0.049"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.04,0.78,0.23"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.036"/><transform name="toWorld"><translate x="0.588" y="0.204" z="-0.008"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.25,0.64,0.7"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.059"/><transform name="toWorld"><translate x="-0.543" y="-0.602" z="0.074"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.39,0.22,0.6"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.078"/><transform name="toWorld"><translate x="-0.685" y="-0.278" z="0.05"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.64,0.88,0.48"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.065"/><transform name="toWorld"><translate x="-0.371" y="-0.354" z="0.235"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.31,0.02,0.5"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.063"/><transform name="toWorld"><translate x="0.244" y="-0.112" z="-0.025"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.93,0.23,0.03"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.04"/><transform name="toWorld"><translate x="-0.227" y="-0.111" z="0.133"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.8,0.74,0.5"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.071"/><transform name="toWorld"><translate x="-0.413" y="0.658" z="-0.005"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.23,0.22,0.76"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.039"/><transform name="toWorld"><translate x="-0.287" y="0.633" z="0.063"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.22,0.42,0.67"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.041"/><transform name="toWorld"><translate x="0.628" y="-0.495" z="0.026"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.97,0.14,0.05"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.074"/><transform name="toWorld"><translate x="-0.616" y="-0.149" z="0.212"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.73,1.0,0.93"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.067"/><transform name="toWorld"><translate x="-0.239" y="-0.44" z="0.226"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.03,0.66,0.38"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.03"/><transform name="toWorld"><translate x="-0.177" y="-0.236" z="-0.057"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.28,0.35,0.96"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.048"/><transform name="toWorld"><translate x="-0.527" y="0.65" z="-0.043"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.82,0.82,0.43"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.076"/><transform name="toWorld"><translate x="-0.631" y="-0.037" z="0.018"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.19,0.36,0.9"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.068"/><transform name="toWorld"><translate x="-0.658" y="-0.125" z="0.18"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.04,0.03,0.06"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.075"/><transform name="toWorld"><translate x="0.588" y="-0.34" z="0.156"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.34,0.27,0.96"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.046"/><transform name="toWorld"><translate x="0.164" y="-0.333" z="0.145"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.28,0.0,0.76"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.031"/><transform name="toWorld"><translate x="0.583" y="0.188" z="0.229"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.23,0.48,0.96"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.051"/><transform name="toWorld"><translate x="0.635" y="-0.159" z="-0.027"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.49,0.93,0.18"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.069"/><transform name="toWorld"><translate x="0.424" y="0.334" z="0.184"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.61,0.33,0.32"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.04"/><transform name="toWorld"><translate x="-0.193" y="0.395" z="-0.091"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.75,0.25,0.06"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.079"/><transform name="toWorld"><translate x="-0.653" y="0.074" z="0.001"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.88,0.99,0.26"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.065"/><transform name="toWorld"><translate x="-0.582" y="-0.565" z="0.064"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.45,0.23,0.42"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.072"/><transform name="toWorld"><translate x="0.168" y="0.244" z="0.157"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.66,0.12,0.84"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.067"/><transform name="toWorld"><translate x="-0.289" y="0.094" z="0.018"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.2,0.25,0.25"/></bsdf></shape>

    <shape type="rectangle">
        <ref name="bsdf" id="surfaceMaterial"/>
        <transform name="toWorld">
            <scale x="10" y="10" z="1"/>
            <lookat origin="0,0,-0.19" target="-2.5,-2.5,10" up="0,0,1"/>
        </transform>
    </shape>

    <shape type="sphere">
        <float name="radius" value="1.6"/>
        <transform name="toWorld">
            <translate x="0" y="0" z="5"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="10,10,10"/>
        </emitter>
    </shape>

    <emitter type="constant">
        <rgb name="radiance" value="0.35,0.35,0.35"/>
    </emitter>
</scene>
