<!-- Image-based lighting only: an environment map (sky.exr, written by
     scripts/mitsuba_plugin_reference.py: a sky gradient over a dark ground and a small, bright
     sun that importance sampling must find), rotated by to_world and scaled, lights four
     spheres: smooth plastic, rough plastic (GGX, nonlinear), a Beckmann rough conductor and an
     anisotropic GGX one. -->
<scene version="3.0.0">
	<default name="sky_angle" value="40"/>
	<include filename="room.xml"/>
	<emitter type="envmap">
		<string name="filename" value="sky.exr"/>
		<float name="scale" value="1.5"/>
		<transform name="to_world">
			<rotate y="1" angle="$sky_angle"/>
		</transform>
	</emitter>
	<shape type="sphere">
		<point name="center" x="-1.7" y="0.55" z="0.4"/>
		<float name="radius" value="0.55"/>
		<bsdf type="plastic">
			<rgb name="diffuse_reflectance" value="0.7, 0.15, 0.1"/>
			<float name="int_ior" value="1.6"/>
		</bsdf>
	</shape>
	<shape type="sphere">
		<point name="center" x="-0.5" y="0.55" z="-0.4"/>
		<float name="radius" value="0.55"/>
		<bsdf type="roughplastic">
			<string name="distribution" value="ggx"/>
			<float name="alpha" value="0.2"/>
			<rgb name="diffuse_reflectance" value="0.1, 0.3, 0.75"/>
			<boolean name="nonlinear" value="true"/>
		</bsdf>
	</shape>
	<shape type="sphere">
		<point name="center" x="0.7" y="0.55" z="0.3"/>
		<float name="radius" value="0.55"/>
		<bsdf type="roughconductor">
			<string name="distribution" value="beckmann"/>
			<float name="alpha" value="0.15"/>
			<string name="material" value="Cu"/>
		</bsdf>
	</shape>
	<shape type="sphere">
		<point name="center" x="1.8" y="0.5" z="-0.6"/>
		<float name="radius" value="0.5"/>
		<bsdf type="roughconductor">
			<string name="distribution" value="ggx"/>
			<float name="alpha_u" value="0.05"/>
			<float name="alpha_v" value="0.35"/>
			<string name="material" value="Al"/>
		</bsdf>
	</shape>
</scene>
