<!-- An anisotropic GGX aluminium (alpha_u 0.03, alpha_v 0.4) on curved shapes, where the
     shading frame's tangent (dp_du, made orthogonal to the shading normal) decides the
     highlights' direction: a PLY blob and an OBJ torus with vertex normals and uvs, and an
     analytic sphere. Lit by an area light and a dim sky. -->
<scene version="3.0.0">
	<default name="alpha_u" value="0.03"/>
	<include filename="room.xml"/>
	<emitter type="constant"><rgb name="radiance" value="0.3, 0.3, 0.3"/></emitter>
	<shape type="rectangle">
		<boolean name="flip_normals" value="true"/>
		<transform name="to_world">
			<scale x="0.8" y="0.6"/>
			<rotate x="1" angle="-90"/>
			<translate x="0.6" y="3.2" z="1"/>
		</transform>
		<emitter type="area"><rgb name="radiance" value="16, 15, 13"/></emitter>
	</shape>
	<bsdf type="roughconductor" id="brushed">
		<string name="material" value="Al"/>
		<string name="distribution" value="ggx"/>
		<float name="alpha_u" value="$alpha_u"/>
		<float name="alpha_v" value="0.4"/>
	</bsdf>
	<shape type="ply">
		<string name="filename" value="blob.ply"/>
		<transform name="to_world">
			<rotate y="1" angle="30"/>
			<scale value="0.7"/>
			<translate x="-1.1" y="0.8" z="0.6"/>
		</transform>
		<ref id="brushed"/>
	</shape>
	<shape type="obj">
		<string name="filename" value="torus.obj"/>
		<transform name="to_world">
			<rotate x="1" angle="50"/>
			<scale value="0.6"/>
			<translate x="1.1" y="0.8" z="0.6"/>
		</transform>
		<ref id="brushed"/>
	</shape>
	<shape type="sphere">
		<point name="center" x="0" y="1.8" z="-1"/>
		<float name="radius" value="0.5"/>
		<ref id="brushed"/>
	</shape>
</scene>
